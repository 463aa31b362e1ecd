// vnl_svd<float> (ITK 5.2's v3p netlib ssvdc, which NiftiImageIO runs on the
// 4 x 4 sform) on random sform-shaped matrices, each in a forked child with a
// 1 s alarm: how many never return. Not built by CMake; the analysis of
// tests/fuzz/open/image/nifti-sform-svd-hang (docs/fuzzing.md, "Left open").
//   g++ -O1 -I/usr/include/ITK-5.2 tests/fuzz/tools/svd_float_stress.cpp -o /tmp/svd_float_stress
//       -L/usr/lib -litkvnl_algo-5.2 -litkvnl-5.2 -litkv3p_netlib-5.2   (one command)
//   /tmp/svd_float_stress random N MIN_NORM MAX_NORM MAX_OFFSET MIN_ENTRY MAX_ENTRY SEED MIN_DET_RATIO
//     entries 35% zero, 10% +-1, else log-uniform in [MIN_ENTRY, MAX_ENTRY]
//     with a random sign; kept only if every column of the 3 x 3 part has a
//     norm in [MIN_NORM, MAX_NORM], every offset is at most MAX_OFFSET and
//     |det| is at least MIN_DET_RATIO times the product of the column norms
//   /tmp/svd_float_stress realistic N NOISE_MIN NOISE_MAX
//     a signed permutation (70%) or a random rotation, times spacings of 0.01
//     to 10 per axis, offsets within +-300, and half of the zeros replaced by
//     noise log-uniform in [NOISE_MIN, NOISE_MAX]
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>

#include <vnl/algo/vnl_svd.h>
#include <vnl/vnl_matrix.h>

namespace {

std::mt19937_64 rng;
double uniform() { return std::uniform_real_distribution<double>(0, 1)(rng); }
double log_uniform(double lo, double hi) { return std::exp(std::log(lo) + uniform() * (std::log(hi) - std::log(lo))); }
double sign() { return uniform() < 0.5 ? -1 : 1; }

// True when vnl_svd<float> of m does not return within a second.
bool hangs(const float (&m)[16]) {
  const pid_t pid = fork();
  if (pid == 0) {
    alarm(1);
    vnl_matrix<float> a(4, 4);
    for (int i = 0; i < 16; ++i) a.data_block()[i] = m[i];
    vnl_svd<float> s(a);
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM;
}

bool random_matrix(float (&m)[16], char** argv) {
  const double min_norm = std::atof(argv[3]), max_norm = std::atof(argv[4]), max_offset = std::atof(argv[5]);
  const double lo = std::atof(argv[6]), hi = std::atof(argv[7]), min_det_ratio = std::atof(argv[9]);
  for (int i = 0; i < 12; ++i) {
    const double r = uniform();
    m[i] = r < 0.35 ? 0.0f : r < 0.45 ? float(sign()) : float(sign() * log_uniform(lo, hi));
  }
  auto e = [&](int r, int c) { return double(m[4 * r + c]); };
  double norms = 1;
  for (int c = 0; c < 3; ++c) {
    const double n = std::sqrt(e(0, c) * e(0, c) + e(1, c) * e(1, c) + e(2, c) * e(2, c));
    if (!(n >= min_norm && n <= max_norm)) return false;
    norms *= n;
  }
  for (int r = 0; r < 3; ++r)
    if (std::fabs(e(r, 3)) > max_offset) return false;
  const double det = e(0, 0) * (e(1, 1) * e(2, 2) - e(1, 2) * e(2, 1)) - e(0, 1) * (e(1, 0) * e(2, 2) - e(1, 2) * e(2, 0)) +
                     e(0, 2) * (e(1, 0) * e(2, 1) - e(1, 1) * e(2, 0));
  return std::fabs(det) >= min_det_ratio * norms;
}

void realistic_matrix(float (&m)[16], double noise_lo, double noise_hi) {
  double rot[3][3] = {};
  if (uniform() < 0.7) {
    static const int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    const int p = int(uniform() * 6) % 6;
    for (int i = 0; i < 3; ++i) rot[i][kPerm[p][i]] = sign();
  } else {
    const double a = uniform() * 6.283, b = uniform() * 6.283, c = uniform() * 6.283;
    const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b), cc = std::cos(c),
                 sc = std::sin(c);
    const double r[3][3] = {{ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc},
                            {sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc},
                            {-sb, cb * sc, cb * cc}};
    std::memcpy(rot, r, sizeof rot);
  }
  double d[16] = {};
  for (int c = 0; c < 3; ++c) {
    const double spacing = log_uniform(0.01, 10);
    for (int r = 0; r < 3; ++r) d[4 * r + c] = rot[r][c] * spacing;
  }
  for (int r = 0; r < 3; ++r) d[4 * r + 3] = (uniform() - 0.5) * 600;
  for (int i = 0; i < 12; ++i)
    if (i % 4 != 3 && d[i] == 0 && uniform() < 0.5) d[i] = sign() * log_uniform(noise_lo, noise_hi);
  for (int i = 0; i < 16; ++i) m[i] = float(d[i]);
}

}  // namespace

int main(int argc, char** argv) {
  const bool realistic = argc == 5 && std::strcmp(argv[1], "realistic") == 0;
  if (!realistic && !(argc == 10 && std::strcmp(argv[1], "random") == 0)) {
    std::fprintf(stderr, "usage: see the header of svd_float_stress.cpp\n");
    return 2;
  }
  const int n = std::atoi(argv[2]);
  rng.seed(realistic ? 99 : std::strtoull(argv[8], nullptr, 10));
  int hung = 0;
  for (int tried = 0; tried < n;) {
    float m[16] = {};
    m[15] = 1;
    if (realistic) realistic_matrix(m, std::atof(argv[3]), std::atof(argv[4]));
    else if (!random_matrix(m, argv)) continue;
    m[15] = 1;
    ++tried;
    if (hangs(m) && ++hung <= 3) {
      std::printf("hangs:");
      for (float v : m) std::printf(" %.9g", v);
      std::printf("\n");
    }
  }
  std::printf("%d of %d hang\n", hung, n);
}
