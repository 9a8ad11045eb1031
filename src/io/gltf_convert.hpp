// SPDX-License-Identifier: MIT
// Conversion of the glTF JSON's top-level elements into the lean structs of gltf_doc.hpp, one
// element at a time (gltf_json.cpp calls it from its parser callback). Internal.
#pragma once

#include "io/gltf_doc.hpp"

#include <nlohmann/json.hpp>

namespace vkskin::io::gltf {

using json = nlohmann::json;

class Converter {
 public:
  Converter(Document& doc, const std::string& file) : doc_(doc), file_(file) {}

  void element(const std::string& array, size_t i, const json& v);
  void top_level(const std::string& key, const json& v);

 private:
  void node(size_t i, const json& v);
  void mesh(size_t i, const json& v);
  void skin(size_t i, const json& v);
  void accessor(size_t i, const json& v);
  void view(size_t i, const json& v);
  void buffer(size_t i, const json& v);
  void animation(size_t i, const json& v);
  void warn(const std::string& item, const std::string& problem) {
    doc_.warnings.push_back(file_ + ": " + item + ": " + problem);
  }

  Document& doc_;
  const std::string& file_;
};

}  // namespace vkskin::io::gltf
