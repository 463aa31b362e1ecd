"""`pip install .`: builds the Python module hord with CMake, offline.

The C++ core is built by CMake (as scripts/setup.sh does) from Debian's
packages (scripts/setup.sh installs them); nothing is downloaded. The tested
command on Debian 12, whose pip refuses to touch the system Python (PEP 668),
installs into a virtual environment that sees Debian's numpy and meshio:

    python3 -m venv --system-site-packages ~/hord-venv
    ~/hord-venv/bin/pip install --no-build-isolation .

Environment: HORD_PIP_BUILD_DIR (default build/pip) is the CMake build
directory (point it at an existing build, e.g. build, to reuse it);
CMAKE_BUILD_PARALLEL_LEVEL (default 2) the number of compile jobs.
"""
import os
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    """Configures the project with CMake and builds only the module target."""

    def build_extension(self, ext):
        build = os.path.abspath(os.environ.get("HORD_PIP_BUILD_DIR", os.path.join(ROOT, "build", "pip")))
        generator = ["-G", "Ninja"] if shutil.which("ninja") else []
        configure = ["cmake", "-S", ROOT, "-B", build, "-DHORD_BUILD_PYTHON=ON"]
        if not os.path.exists(os.path.join(build, "CMakeCache.txt")):  # a fresh tree: just the module
            configure += [*generator, "-DCMAKE_BUILD_TYPE=Release", f"-DPython_EXECUTABLE={sys.executable}",
                          "-DHORD_BUILD_TESTS=OFF", "-DHORD_BUILD_BENCH=OFF"]
        subprocess.check_call(configure)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", "2")
        subprocess.check_call(["cmake", "--build", build, "--target", "hord_python", "-j", jobs])
        built = os.path.join(build, "python", "hord", os.path.basename(self.get_ext_filename(ext.name)))
        if not os.path.exists(built):
            raise RuntimeError(f"hord: CMake did not produce {built} (is pybind11-dev installed?)")
        dest = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        shutil.copyfile(built, dest)


setup(
    name="hord",
    version="0.1.0",
    description="Guaranteed-quality, faithful and homeomorphic meshes of segmented images",
    packages=["hord"],
    package_dir={"": "python"},
    ext_modules=[CMakeExtension("hord._hord")],
    cmdclass={"build_ext": CMakeBuild},
    python_requires=">=3.9",
    install_requires=["numpy"],
    zip_safe=False,
)
