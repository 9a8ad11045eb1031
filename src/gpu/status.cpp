// SPDX-License-Identifier: MIT
#include "gpu/status.hpp"

#include "vkskin/vk/error.hpp"

namespace vkskin::gpu {

Status from_vk(VkResult r) {
  if (r == VK_ERROR_DEVICE_LOST) return fail(StatusCode::DeviceLost, UINT32_MAX, r);
  if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY) {
    return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, r);
  }
  return fail(StatusCode::VulkanFailure, UINT32_MAX, r);
}

const char* Status::message() const {
  switch (code) {
    case StatusCode::Ok: return "ok";
    case StatusCode::EmptyBatch: return "empty batch: no instances";
    case StatusCode::UnknownSkeleton: return "unknown skeleton id";
    case StatusCode::UnknownClip: return "unknown clip id";
    case StatusCode::UnknownMesh: return "unknown mesh id";
    case StatusCode::AssetMismatch: return "clip, mesh, mask or reference belongs to another skeleton";
    case StatusCode::NonFiniteTime: return "time or speed is not finite";
    case StatusCode::NonFiniteTransform: return "world transform is not finite";
    case StatusCode::NonAffineTransform: return "world transform is not affine (last row must be 0 0 0 1)";
    case StatusCode::BatchTooLarge: return "batch too large for the device's buffer limits";
    case StatusCode::OutOfDeviceMemory: return "batch does not fit in device memory";
    case StatusCode::DeviceLost: return "Vulkan device lost; recreate the context";
    case StatusCode::Timeout: return "GPU frame timed out; the device is treated as lost";
    case StatusCode::VulkanFailure: return "Vulkan call failed";
    case StatusCode::LoopLimit:
      return "batch needs more shader loop iterations per GPU thread than the 49152 the evaluator allows "
             "(lavapipe silently ends loops after 65535): a hierarchy level too wide for the workgroup scheme";
    case StatusCode::NonFiniteResult:
      return "a joint matrix or skinned vertex is not finite (float32 overflow); no result";
    case StatusCode::BadLayer:
      return "bad layer stack: more than 8 layers, a layer range outside the layer records, a weight outside [0, 1] "
             "or not finite, an unknown mode or wrap, or a reference on a normal layer";
    case StatusCode::UnknownMask: return "unknown mask id";
    case StatusCode::UnknownReference: return "unknown reference pose id";
    case StatusCode::BadIk:
      return "bad IK request: a range outside the requests, or a request that is not valid for the instance's skeleton";
    case StatusCode::NoResidentBatch: return "no resident batch prepared (prepare_resident, not followed by evaluate)";
    case StatusCode::NullCommandBuffer: return "record_frame: the command buffer is VK_NULL_HANDLE";
    case StatusCode::NoRecordedFrame: return "finish_recorded_frame without a frame recorded by record_frame";
    case StatusCode::BadMorphWeights: return "morph weights outside FrameOptions::morph_weights, or not finite";
  }
  return "unknown status";
}

std::string describe(const Status& status) {
  std::string s = status.message();
  if (status.layer != UINT32_MAX) s = "layer " + std::to_string(status.layer) + ": " + s;
  if (status.instance != UINT32_MAX) s = "instance " + std::to_string(status.instance) + ": " + s;
  if (status.result != VK_SUCCESS) s += std::string(" (") + vk_result_name(status.result) + ")";
  return s;
}

}  // namespace vkskin::gpu
