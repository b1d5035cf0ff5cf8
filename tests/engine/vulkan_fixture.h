#pragma once
// Every test that touches Vulkan runs on lavapipe (CTest sets VK_DRIVER_FILES) with the validation
// layers on; any validation warning or error fails the test, including those at destruction (leaks).
// polyscope's habit of turning render errors into test failures.
#include <gtest/gtest.h>

#include <memory>

#include "engine/vk/context.h"

namespace engine::test {

class VulkanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    vk::ContextOptions options;
    options.validation = true;
    options.log = log_;
    ctx_ = std::make_unique<vk::Context>(options);
  }
  void TearDown() override {
    release();
    EXPECT_EQ(log_->errors.load(), 0) << "validation errors";
    EXPECT_EQ(log_->warnings.load(), 0) << "validation warnings";
    for (const auto& m : log_->messages) ADD_FAILURE() << m;
  }
  // Tests that own Vulkan objects override this to destroy them before the context goes.
  virtual void release_objects() {}
  vk::Context& ctx() { return *ctx_; }

 private:
  void release() {
    release_objects();
    ctx_.reset();
  }
  std::shared_ptr<vk::ValidationLog> log_ = std::make_shared<vk::ValidationLog>();
  std::unique_ptr<vk::Context> ctx_;
};

}  // namespace engine::test
