// SPDX-License-Identifier: MIT
#include "app/gpu_session.hpp"

#include "vkskin/model/error.hpp"

#include <cstdio>

namespace vkskin::app {

GpuSession::GpuSession(const DeviceArgs& args, const std::string& file, gpu::EvaluatorOptions options) {
  vk::ContextOptions context_options;
  context_options.device = args.device;
  context_options.validation = args.validation ? vk::Validation::Required : vk::Validation::Off;
  if (args.validation) {
    context_options.on_message = [](vk::MessageSeverity, std::string_view message) {
      std::fprintf(stderr, "warning: validation: %.*s\n", int(message.size()), message.data());
    };
  }
  try {
    context_ = std::make_unique<vk::Context>(context_options);
  } catch (const std::exception& e) {
    throw Error(file + ": vulkan", std::string(e.what()) + " (try --backend cpu)");
  }
  evaluator_ = std::make_unique<gpu::Evaluator>(*context_, options);
}

void GpuSession::check_validation(const std::string& file) const {
  if (context_->validation_message_count() > 0) {
    throw Error(file + ": vulkan validation",
                std::to_string(context_->validation_message_count()) + " messages, last: " +
                    context_->last_validation_message());
  }
}

}  // namespace vkskin::app
