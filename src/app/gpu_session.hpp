// SPDX-License-Identifier: MIT
// A Vulkan context and evaluator for one command, with the CLI's error wording.
#pragma once

#include "app/commands.hpp"
#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/vk/context.hpp"

#include <memory>
#include <string>

namespace vkskin::app {

class GpuSession {
 public:
  // Throws vkskin::Error "<file>: vulkan: <problem> (try --backend cpu)" when no device works.
  GpuSession(const DeviceArgs& args, const std::string& file, gpu::EvaluatorOptions options = {});
  gpu::Evaluator& evaluator() { return *evaluator_; }
  vk::Context& context() { return *context_; }
  // With --validate, any validation message is an error.
  void check_validation(const std::string& file) const;

 private:
  std::unique_ptr<vk::Context> context_;
  std::unique_ptr<gpu::Evaluator> evaluator_;
};

}  // namespace vkskin::app
