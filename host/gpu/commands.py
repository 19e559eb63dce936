"""Command buffers, recorded once and resubmitted, with timestamp queries.

A ``Recording`` wraps one primary command buffer and its fence. Passes are
recorded between named timestamps (``rec.mark("raster")``); after a submit
``rec.timings()`` gives milliseconds per named span.
"""

from __future__ import annotations

import time

import numpy as np

from polyshade.gpu.memory import Buffer


def groups_1d(n: int, group: int = 64) -> tuple[int, int]:
    """A 2D grid of ``group``-lane workgroups covering n lanes within 65,535 per dimension."""
    groups = max(1, -(-n // group))
    gx = min(groups, 65535)
    return gx, -(-groups // gx)


def _check(vk, result: int, what: str):
    if result != vk.VK_SUCCESS:
        raise vk.exception_codes[result](what)


class CommandPool:
    def __init__(self, ctx):
        vk = ctx.vk
        self.ctx = ctx
        self.handle = vk.vkCreateCommandPool(
            ctx.device,
            vk.VkCommandPoolCreateInfo(
                queueFamilyIndex=ctx.queue_family, flags=vk.VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT
            ),
            None,
        )

    def destroy(self):
        if self.handle is not None:
            self.ctx.vk.vkDestroyCommandPool(self.ctx.device, self.handle, None)
            self.handle = None


class Recording:
    """One command buffer + fence + timestamp pool of ``max_marks`` queries."""

    def __init__(self, ctx, pool: CommandPool, max_marks: int = 64):
        vk = ctx.vk
        self.ctx, self.vk = ctx, vk
        self.cb = vk.vkAllocateCommandBuffers(
            ctx.device,
            vk.VkCommandBufferAllocateInfo(
                commandPool=pool.handle, level=vk.VK_COMMAND_BUFFER_LEVEL_PRIMARY, commandBufferCount=1
            ),
        )[0]
        self.fence = vk.vkCreateFence(ctx.device, vk.VkFenceCreateInfo(), None)
        self.max_marks = max_marks
        self.queries = vk.vkCreateQueryPool(
            ctx.device,
            vk.VkQueryPoolCreateInfo(queryType=vk.VK_QUERY_TYPE_TIMESTAMP, queryCount=max_marks),
            None,
        )
        self.marks: list[str] = []
        self._pool = pool
        self._submit_info = self._fences = self._ticks = self._query_buffer = None
        self.submit_ms = 0.0

    # -- recording --------------------------------------------------------

    def begin(self):
        vk = self.vk
        vk.vkBeginCommandBuffer(self.cb, vk.VkCommandBufferBeginInfo())
        vk.vkCmdResetQueryPool(self.cb, self.queries, 0, self.max_marks)
        self.marks = []

    def end(self):
        n = len(self.marks)
        if n >= 2:
            # the timestamps land in a mapped buffer at the end of the work:
            # reading them costs no driver call after the fence
            if self._query_buffer is None:
                self._query_buffer = Buffer(self.ctx, 8 * self.max_marks, name="timestamps")
                self._ticks = self._query_buffer.array(np.uint64, self.max_marks)
            # WAIT: the copy waits for every timestamp to be written
            self.vk.vkCmdCopyQueryPoolResults(self.cb, self.queries, 0, n, self._query_buffer.handle, 0, 8,
                                              self.vk.VK_QUERY_RESULT_64_BIT | self.vk.VK_QUERY_RESULT_WAIT_BIT)
            self.barrier()
        self.vk.vkEndCommandBuffer(self.cb)

    def mark(self, name: str):
        """A timestamp after all previous work; spans run from one mark to the next."""
        vk = self.vk
        if len(self.marks) >= self.max_marks:
            raise RuntimeError("too many timestamp marks in one recording")
        vk.vkCmdWriteTimestamp(self.cb, vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, self.queries, len(self.marks))
        self.marks.append(name)

    def barrier(self):
        """Make every earlier shader/transfer write visible to every later read."""
        vk = self.vk
        mb = vk.VkMemoryBarrier(
            srcAccessMask=vk.VK_ACCESS_SHADER_WRITE_BIT | vk.VK_ACCESS_TRANSFER_WRITE_BIT,
            dstAccessMask=vk.VK_ACCESS_SHADER_READ_BIT | vk.VK_ACCESS_SHADER_WRITE_BIT
            | vk.VK_ACCESS_INDIRECT_COMMAND_READ_BIT | vk.VK_ACCESS_TRANSFER_READ_BIT
            | vk.VK_ACCESS_TRANSFER_WRITE_BIT | vk.VK_ACCESS_HOST_READ_BIT,
        )
        stages = vk.VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | vk.VK_PIPELINE_STAGE_TRANSFER_BIT
        vk.vkCmdPipelineBarrier(
            self.cb, stages,
            stages | vk.VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT | vk.VK_PIPELINE_STAGE_HOST_BIT,
            0, 1, [mb], 0, None, 0, None,
        )

    def fill(self, buffer, value: int, size: int | None = None):
        """Fill ``size`` bytes (a multiple of 4) with the 32-bit word ``value``."""
        self.vk.vkCmdFillBuffer(self.cb, buffer.handle, 0, buffer.size if size is None else size, value)

    def dispatch(self, cpass, groups, push: bytes = b"", set_index: int = 0):
        vk = self.vk
        self._bind(cpass, push, set_index)
        gx, gy, gz = (tuple(groups) + (1, 1))[:3]
        if gx and gy and gz:
            vk.vkCmdDispatch(self.cb, gx, gy, gz)

    def dispatch_indirect(self, cpass, buffer, offset: int = 0, push: bytes = b"", set_index: int = 0):
        self._bind(cpass, push, set_index)
        self.vk.vkCmdDispatchIndirect(self.cb, buffer.handle, offset)

    def _bind(self, cpass, push, set_index=0):
        vk = self.vk
        vk.vkCmdBindPipeline(self.cb, vk.VK_PIPELINE_BIND_POINT_COMPUTE, cpass.pipeline)
        vk.vkCmdBindDescriptorSets(
            self.cb, vk.VK_PIPELINE_BIND_POINT_COMPUTE, cpass.layout, 0, 1, [cpass.sets[set_index]], 0, None
        )
        if push:
            if len(push) != cpass.push_size:
                raise ValueError(f"{cpass.name}: push constants are {len(push)} bytes, layout says {cpass.push_size}")
            self._push = vk.ffi.new("char[]", push)
            vk.vkCmdPushConstants(self.cb, cpass.layout, vk.VK_SHADER_STAGE_COMPUTE_BIT, 0, len(push), self._push)

    def image_for_shaders(self, image):
        """Discard the image's contents and make it writable by compute shaders (GENERAL)."""
        vk = self.vk
        self._image_barrier(image, vk.VK_IMAGE_LAYOUT_UNDEFINED, vk.VK_IMAGE_LAYOUT_GENERAL,
                            0, vk.VK_ACCESS_SHADER_WRITE_BIT,
                            vk.VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, vk.VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT)

    def image_for_copy(self, image):
        """After the shaders' writes, make the image a copy source (TRANSFER_SRC_OPTIMAL)."""
        vk = self.vk
        self._image_barrier(image, vk.VK_IMAGE_LAYOUT_GENERAL, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                            vk.VK_ACCESS_SHADER_WRITE_BIT, vk.VK_ACCESS_TRANSFER_READ_BIT,
                            vk.VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, vk.VK_PIPELINE_STAGE_TRANSFER_BIT)

    def _image_barrier(self, image, old, new, src_access, dst_access, src_stage, dst_stage):
        vk = self.vk
        b = vk.VkImageMemoryBarrier(
            srcAccessMask=src_access,
            dstAccessMask=dst_access,
            oldLayout=old,
            newLayout=new,
            srcQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED,
            dstQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED,
            image=image.handle,
            subresourceRange=image.range,
        )
        vk.vkCmdPipelineBarrier(self.cb, src_stage, dst_stage, 0, 0, None, 0, None, 1, [b])

    def copy_image_to_buffer(self, image, buffer, rows: int | None = None):
        vk = self.vk
        rows = image.height if rows is None else rows
        region = vk.VkBufferImageCopy(
            bufferOffset=0, bufferRowLength=0, bufferImageHeight=0,
            imageSubresource=vk.VkImageSubresourceLayers(
                aspectMask=vk.VK_IMAGE_ASPECT_COLOR_BIT, mipLevel=0, baseArrayLayer=0, layerCount=1
            ),
            imageOffset=vk.VkOffset3D(x=0, y=0, z=0),
            imageExtent=vk.VkExtent3D(width=image.width, height=rows, depth=1),
        )
        vk.vkCmdCopyImageToBuffer(self.cb, image.handle, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, buffer.handle, 1, [region])

    # -- running ----------------------------------------------------------

    def submit(self):
        """Run the recording and wait for it; ``submit_ms``: host time from submit to the fence."""
        vk, dev = self.vk, self.ctx.device
        if self._submit_info is None:
            # made once, and the driver entry points called as they are (the
            # binding's wrappers convert every argument on every call): a
            # re-render costs three driver calls and no allocation
            self._submit_info = vk.VkSubmitInfo(pCommandBuffers=[self.cb])  # owns its command-buffer array
            self._submit_ptr = vk.ffi.addressof(self._submit_info)
            self._fences = vk.ffi.new("VkFence[1]", [self.fence])
        lib = vk.lib
        t0 = time.perf_counter()
        _check(vk, lib.vkResetFences(dev, 1, self._fences), "vkResetFences")
        _check(vk, lib.vkQueueSubmit(self.ctx.queue, 1, self._submit_ptr, self.fence), "vkQueueSubmit")
        _check(vk, lib.vkWaitForFences(dev, 1, self._fences, vk.VK_TRUE, 2**63 - 1), "vkWaitForFences")
        self.submit_ms = 1e3 * (time.perf_counter() - t0)

    def timings(self) -> dict:
        """Milliseconds of each span ``marks[i-1] -> marks[i]``, keyed by ``marks[i]``."""
        n = len(self.marks)
        if n < 2 or self._ticks is None:
            return {}
        # a few plain integers: Python arithmetic beats numpy's per-call cost here
        ticks = self._ticks[:n].tolist()
        scale = self.ctx.info.timestamp_period_ns * 1e-6
        out: dict = {}
        for i, name in enumerate(self.marks[1:]):
            out[name] = out.get(name, 0.0) + (ticks[i + 1] - ticks[i]) * scale
        return out

    def destroy(self):
        if self.fence is None:
            return
        vk, dev = self.vk, self.ctx.device
        if self._query_buffer is not None:
            self._query_buffer.destroy()
        vk.vkDestroyQueryPool(dev, self.queries, None)
        vk.vkDestroyFence(dev, self.fence, None)
        vk.vkFreeCommandBuffers(dev, self._pool.handle, 1, [self.cb])
        self.fence = None
