#include "engine/render/target.h"

#include "engine/vk/barrier.h"

namespace engine {

void record_frame(VkCommandBuffer cmd, int frame, const FrameRecorder& recorder, const FramePasses& passes,
                  const std::array<float, 3>& background) {
  if (recorder.before_pass) recorder.before_pass(cmd, frame);
  FrameImage image = passes.image;
  image.background = background;
  if (recorder.fill) {
    vk::image_barrier(cmd, passes.image.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                      VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                      {VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, 0},
                      {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT});
    recorder.fill(cmd, frame, image);
    vk::image_barrier(cmd, passes.image.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                      VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT},
                      {VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
                       VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT});
  }
  VkClearValue clear[2];
  clear[0].color = {{background[0], background[1], background[2], 1.0f}};
  clear[1].depthStencil = {1.0f, 0};
  VkRenderPassBeginInfo begin{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
  begin.renderPass = recorder.fill ? passes.load : passes.clear;
  begin.framebuffer = passes.framebuffer;
  begin.renderArea = {{0, 0}, passes.image.extent};
  begin.clearValueCount = 2;
  begin.pClearValues = clear;
  vkCmdBeginRenderPass(cmd, &begin, VK_SUBPASS_CONTENTS_INLINE);
  const VkExtent2D e = passes.image.extent;
  const VkViewport viewport{0, 0, static_cast<float>(e.width), static_cast<float>(e.height), 0, 1};
  const VkRect2D scissor{{0, 0}, e};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &scissor);
  if (recorder.in_pass) recorder.in_pass(cmd, frame);
  vkCmdEndRenderPass(cmd);
}

}  // namespace engine
