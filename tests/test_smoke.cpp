#include <gtest/gtest.h>

#include "hord/phantom.hpp"

TEST(Phantom, CatalogueBuilds) {
  for (const auto& p : hord::phantom_catalogue()) {
    auto im = hord::make_phantom(p.name, 16);
    ASSERT_TRUE(im.ok()) << im.error();
  }
}
