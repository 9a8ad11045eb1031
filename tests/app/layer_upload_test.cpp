// SPDX-License-Identifier: MIT
// runtime::upload_layer_stack: a stack uploaded again reuses its masks and reference poses (a
// script evaluating in a loop must not grow the evaluator), and a new mask or reference is added.
#include "vkskin/runtime/evaluate.hpp"
#include "vkskin/vk/context.hpp"

#include <gtest/gtest.h>

#include <filesystem>

using namespace vkskin;

namespace {

TEST(LayerUpload, TheSameStackTwiceAddsNoMaskOrReference) {
  vk::ContextOptions o;
  o.validation = vk::Validation::Required;
  vk::Context ctx(o);
  {
    gpu::Evaluator evaluator(ctx);
    const io::Asset asset = io::load_model(std::filesystem::path(VKSKIN_MODELS_DIR) / "Fox.glb");
    ASSERT_GE(asset.clips.size(), 2u);
    GpuAsset uploaded = upload_asset(evaluator, asset);

    const std::string joint = asset.skeleton.names.at(1);
    std::vector<JointMask> masks = {build_joint_mask(asset.skeleton, {{joint, 1.0f}}),
                                    build_joint_mask(asset.skeleton, {{joint, 0.5f}})};
    LayerStack stack;
    stack.references.push_back({ClipId(1), 0.25});
    Layer base;
    base.clip = ClipId(0);
    Layer additive;
    additive.clip = ClipId(1);
    additive.mode = LayerMode::Additive;
    additive.mask = MaskId(0);
    additive.reference = ReferenceId(0);
    stack.layers = {base, additive};

    const std::vector<Layer> first = upload_layer_stack(evaluator, uploaded, stack, masks);
    const size_t mask_count = evaluator.mask_count(), reference_count = evaluator.reference_count();
    EXPECT_EQ(uploaded.masks.size(), 1u);  // only the mask a layer uses
    EXPECT_EQ(uploaded.references.size(), 1u);
    const std::vector<Layer> again = upload_layer_stack(evaluator, uploaded, stack, masks);
    EXPECT_EQ(evaluator.mask_count(), mask_count);
    EXPECT_EQ(evaluator.reference_count(), reference_count);
    ASSERT_EQ(again.size(), first.size());
    for (size_t k = 0; k < first.size(); ++k) {
      EXPECT_EQ(again[k].clip, first[k].clip);
      EXPECT_EQ(again[k].mask, first[k].mask);
      EXPECT_EQ(again[k].reference, first[k].reference);
    }

    // Another mask's weights and another reference time are new values: one upload each.
    stack.layers[1].mask = MaskId(1);
    stack.references[0].time = 0.5;
    const std::vector<Layer> other = upload_layer_stack(evaluator, uploaded, stack, masks);
    EXPECT_EQ(evaluator.mask_count(), mask_count + 1);
    EXPECT_EQ(evaluator.reference_count(), reference_count + 1);
    EXPECT_NE(other[1].mask, first[1].mask);
    EXPECT_NE(other[1].reference, first[1].reference);
  }
  EXPECT_EQ(ctx.validation_message_count(), 0u) << ctx.last_validation_message();
}

}  // namespace
