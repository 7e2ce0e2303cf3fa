// The console tests' vocabularies: an organization file's console: section, loaded from this
// source tree (config/organizations/NAME.yaml) so that the tests use the files' own names.
//
//   Model m{"laptop", 0, console_vocabulary("ied"), "config/organizations/ied.yaml"};
//
// Thread-safety: a pure function (reads the file each call).
#pragma once

#include <string>

#include <gtest/gtest.h>

#include "cadre/console/model.hpp"
#include "cadre/reorg/config/loader.hpp"

namespace cadre::console::test_support {

inline Vocabulary console_vocabulary(const std::string& organization) {
  const std::string path = std::string{CADRE_SOURCE_DIR} + "/config/organizations/" + organization + ".yaml";
  auto file = reorg::config::load_organization_file(path);
  EXPECT_TRUE(file.has_value()) << (file ? "" : file.error().message);
  if (!file) return {};
  EXPECT_TRUE(file->console.has_value()) << path << " has no console: section";
  return file->console.value_or(Vocabulary{});
}

}  // namespace cadre::console::test_support
