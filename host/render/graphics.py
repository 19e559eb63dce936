"""The graphics backend: the same scene drawn by lavapipe's own vertex + fragment pipeline.

``render.backend = "graphics"`` (``--backend graphics``) swaps GpuScene for
GraphicsScene: the baseline the compute pipeline is measured against, and an
independent second implementation of the contract. One frame per band:

    clear (render-pass load) -> draw (one unindexed draw per run of faces
    with the same cull mode, in face order) -> copy colour and keys to buffers

What it shares with the compute backend: Prepared, the eye-relative vertex
data, the lighting include (shade/lights.glsl, bindings 7 and 8, uniform
buffers where both fit the device's range: polyshade.render.uniform_rows)
and the visibility-key format. What it does not share: clipping, snapping, coverage
and interpolation are lavapipe's fixed function (rasterization.md's rules are
Vulkan's defaults, so the images agree; tests/test_graphics_backend.py says
how closely and why not exactly).

Choices:

- Vertex pulling with an unindexed draw: draw vertex ``i`` is corner
  ``i % 3`` of triangle ``i // 3``, so every corner knows its triangle and the
  triangle index reaches the fragment shader as a flat varying equal at all
  three corners. ``gl_PrimitiveID`` would need the geometryShader feature in a
  fragment shader, which the context does not enable. The price: three
  vertex invocations per triangle instead of about one per vertex.
- Flat: the provoking (first) corner lights the facet; the colour is a flat
  varying. Gouraud: per-corner lighting, clamped, interpolated by the
  rasterizer. Phong: position and normal varyings, lit per fragment.
- ``perspective`` is ``smooth``, ``screen`` is ``noperspective``; Vulkan
  interpolates clipped vertices linearly in clip space, as the contract says.
- Cull mode is per object but fixed per pipeline: faces are drawn in runs of
  equal cull mode, in order, with a cull-back and a cull-none pipeline.
  Two-sided lighting uses ``gl_FrontFacing``.
- Depth test LESS on a D32_SFLOAT attachment, triangles drawn in index order:
  on equal depth the first drawn, the lower index, keeps the pixel.
- Keys: an RG32_UINT attachment holding ``(tri << 2, depth bits)``, which a
  little-endian uint64 view reads as the compute backend's
  ``depth bits << 32 | tri << 2``; the clear value is all ones (background).
- Vulkan clip space (y down, z in [0, w]) is made from the OpenGL-style
  projection in the vertex shader: ``(x, -y, (z + w) / 2, w)``.
- Bands: the colour attachment stays within BAND_BYTES; a band is the full
  image's viewport shifted up by ``y0`` and scissored to the band's rows.
- Shading arithmetic is in the scene's precision (``real``); varyings and
  their interpolation are float32, the rasterizer's.
"""

from __future__ import annotations

import struct
import time

import numpy as np

from polyshade.gpu.commands import Recording
from polyshade.errors import DeviceError, InputError
from polyshade.gpu.layouts import GRAPHICS_BINDINGS as BINDINGS
from polyshade.gpu.layouts import GRAPHICS_PUSH, light_rows, material_rows
from polyshade.shading.modes import MODES, PRECISION_BITS, arithmetic_defines
from polyshade.gpu.memory import STORAGE, UNIFORM, Buffer, Image
from polyshade.render.backend import UPLOADED
from polyshade.render.chunks import chunk_prepared
from polyshade.render.plan import grey_point_lights
from polyshade.render.uniform_rows import uniform_rows_defines
from polyshade.scene.prepared import Prepared
from polyshade.gpu.shaders import compile_glsl

BAND_BYTES = 256 << 20  # RGBA32F colour attachment per band: 4096 x 4096 is one band
EMPTY_KEY = np.uint64(0xFFFFFFFFFFFFFFFF)


class Attachment(Image):
    """A 2D image rendered into and copied out (TRANSFER_SRC after the render pass)."""

    def __init__(self, ctx, width: int, height: int, fmt, usage, aspect, name: str = ""):
        super().__init__(ctx, width, height, fmt, usage, aspect, name=name)


class _Handles:
    """Render pass, framebuffer, descriptor set and pipelines, destroyed in reverse order."""

    def __init__(self, ctx):
        self.ctx = ctx
        self._made: list = []  # (destroy function, handle)

    def add(self, destroy, handle):
        self._made.append((destroy, handle))
        return handle

    def destroy(self):
        dev = self.ctx.device
        for destroy, handle in reversed(self._made):
            destroy(dev, handle, None)
        self._made = []


def _spec_info(vk, spec: dict, keep: list):
    """VkSpecializationInfo of 32-bit integer constants; ``keep`` holds the cffi memory alive."""
    entries = [vk.VkSpecializationMapEntry(constantID=cid, offset=4 * i, size=4) for i, cid in enumerate(sorted(spec))]
    data = vk.ffi.new("char[]", b"".join(struct.pack("<I", int(spec[c])) for c in sorted(spec)))
    keep += [entries, data]
    return vk.VkSpecializationInfo(pMapEntries=entries, dataSize=4 * len(spec), pData=data)


class GraphicsScene:
    """Buffers, pipelines and recordings for one prepared scene on the graphics pipeline: a Backend.

    Options the compute passes have and a graphics pipeline does not
    (``output="rgba8"``, chunks, shade runs, the general variant) are refused.
    """

    output = "float"
    chunks = 1
    submit_ms = copy_ms = 0.0  # of the last band run

    def __init__(self, ctx, pool, prep: Prepared, max_band_rows: int | None = None, *, output: str = "float",
                 shader_defines: dict | None = None, specialize: bool = True, max_chunk_faces: int | None = None,
                 color_target: str = "buffer", shade_run: int | None = None):
        unsupported = {f"output {output}": output != "float", "specialize=False": not specialize,
                       f"max_chunk_faces {max_chunk_faces}": max_chunk_faces is not None,
                       f"color_target {color_target}": color_target != "buffer",
                       f"shade_run {shade_run}": shade_run is not None}
        bad = [k for k, on in unsupported.items() if on]
        if bad:
            raise InputError(f"backend graphics: {', '.join(bad)}: for the compute backend only")
        self.ctx, self.pool, self.prep = ctx, pool, prep
        self.shader_defines = dict(shader_defines or {})
        self._owned: list = []
        self._handles = _Handles(ctx)
        try:
            self._build(max_band_rows)
        except Exception:
            self.destroy()
            raise

    # -- construction ----------------------------------------------------------

    def _buffer(self, size, name="", usage=(STORAGE,)):
        b = Buffer(self.ctx, size, usage, name)
        self._owned.append(b)
        return b

    def _upload(self, array, name, usage=(STORAGE,)):
        array = np.ascontiguousarray(array)
        b = self._buffer(array.nbytes, name, usage)
        b.write(array)
        return b

    def _build(self, max_band_rows):
        ctx, p = self.ctx, self.prep
        vk = ctx.vk
        families = vk.vkGetPhysicalDeviceQueueFamilyProperties(ctx.physical)
        if not families[ctx.queue_family].queueFlags & vk.VK_QUEUE_GRAPHICS_BIT:
            raise DeviceError(f"backend graphics: the queue of {ctx.info.name} has no graphics support")
        if p.precision == "fp64" and not ctx.info.float64:
            raise DeviceError(f"precision fp64: {ctx.info.name} has no shaderFloat64")
        if p.precision == "fp16" and not ctx.info.float16:
            raise DeviceError(f"precision fp16: {ctx.info.name} has no shaderFloat16")
        W, H = p.width, p.height
        # the vertices in the order the faces first use them, as the compute backend numbers them
        # (polyshade.render.chunks): the same vertex data for both, and reads near one another
        p = chunk_prepared(p, 0, len(p.faces))
        nv, nf = len(p.positions), len(p.faces)
        if nf >= 1 << 30:
            raise InputError(f"scene: {nf} triangles; at most {1 << 30} fit the visibility key")
        self.mode, self.n_faces, self.n_vertices = p.mode, nf, nv
        self.face_ids = np.asarray(p.face_ids, np.int64)
        real = np.float64 if p.precision == "fp64" else np.float32

        rows = max(1, min(H, BAND_BYTES // (16 * W)))
        if max_band_rows:
            rows = max(1, min(rows, max_band_rows))
        self.band_rows = rows
        self.bands = [(y0, min(rows, H - y0)) for y0 in range(0, H, rows)]

        # --- scene data (eye-relative positions, as in the compute backend)
        two_sided = p.two_sided[p.face_object].astype(bool) if nf else np.zeros(0, bool)
        faces = np.zeros((max(nf, 1), 4), np.uint32)
        if nf:
            faces[:nf, :3] = p.faces
            faces[:nf, 3] = p.face_object.astype(np.uint32) | (two_sided.astype(np.uint32) << 31)
        pos = np.zeros((max(nv, 1), 4), np.float32)
        pos[:nv, :3] = p.positions - p.eye
        limit = ctx.info.max_storage_buffer_range
        for what, array in (("faces", faces), ("vertices", pos)):
            if array.nbytes > limit:
                raise InputError(f"backend graphics: {len(array):,d} {what} need {array.nbytes:,d} bytes in one "
                                 f"storage buffer, more than the device's {limit:,d} (backend compute draws such "
                                 f"a scene in chunks)")
        b = {"faces": self._upload(faces, "faces"), "positions": self._upload(pos, "positions")}
        if MODES[p.mode].light_at != "facet":
            nrm = np.zeros((max(nv, 1), 4), np.float32)
            nrm[:nv, :3] = p.normals
            b["normals"] = self._upload(nrm, "normals")
        n_dir, n_point = len(p.dir_to_light), len(p.point_position)
        # the materials' and lights' rows: uniform buffers where both fit the device's range, as
        # in the compute backend (polyshade.render.uniform_rows, glsl/shade/lights.glsl UNIFORM_ROWS)
        row_arrays = {"materials": material_rows(p, real), "lights": light_rows(p, real)}
        row_defines = uniform_rows_defines(ctx.info, p.precision, row_arrays.values(), self.shader_defines)
        self.uniform_rows = bool(row_defines)
        for k, a in row_arrays.items():
            b[k] = self._upload(a, k, (UNIFORM,) if self.uniform_rows else (STORAGE,))
        self.buffers = b
        # binding -> "uniform" or "storage", as the descriptor set layout declares it
        self.bindings = {BINDINGS[k]: "uniform" if self.uniform_rows and k in row_arrays else "storage" for k in b}

        push = np.zeros(1, GRAPHICS_PUSH)
        R4 = np.eye(4)
        R4[:3, :3] = p.view[:3, :3]
        push["clip_from_eye_columns"][0] = (p.projection @ R4).T
        push["view_vector"][0] = [*p.view_vector, 1.0 if p.orthographic else 0.0]
        push["ambient"][0, :3] = p.ambient
        push["lights"][0, :2] = [len(p.dir_to_light), len(p.point_position)]
        self._push = vk.ffi.new("char[]", push.tobytes())

        # runs of consecutive faces with one cull mode, drawn in face order
        if nf:
            cuts = np.flatnonzero(np.diff(two_sided.astype(np.int8))) + 1
            starts = np.concatenate([[0], cuts])
            ends = np.concatenate([cuts, [nf]])
            self.runs = [(int(s), int(e), bool(two_sided[s])) for s, e in zip(starts, ends)]
        else:
            self.runs = []

        # --- attachments and read-back buffers (one band's worth)
        usage = vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
        color_aspect = vk.VK_IMAGE_ASPECT_COLOR_BIT
        self.color = Attachment(ctx, W, rows, vk.VK_FORMAT_R32G32B32A32_SFLOAT, usage, color_aspect, "color")
        self._owned.append(self.color)
        self.keys = Attachment(ctx, W, rows, vk.VK_FORMAT_R32G32_UINT, usage, color_aspect, "keys")
        self._owned.append(self.keys)
        self.depth = Attachment(ctx, W, rows, vk.VK_FORMAT_D32_SFLOAT, vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                                vk.VK_IMAGE_ASPECT_DEPTH_BIT, "depth")
        self._owned.append(self.depth)
        self.readback = self._buffer(W * rows * 16, "readback")
        self.key_readback = self._buffer(W * rows * 8, "key_readback")

        self.defines = {
            "PRECISION": PRECISION_BITS[p.precision],
            **MODES[p.mode].defines,
            "TWO_SIDED": int(bool(two_sided.any())),
            "SCREEN_INTERPOLATION": int(p.interpolation == "screen" and MODES[p.mode].weights),
            **{t.define: 1 for t in p.lighting.light_terms},
            # shade/lights.glsl: lighting terms present, light counts as specialization constants
            "LIT": 1,
            "SPECIALIZED": 1,
            **arithmetic_defines(p.arithmetic),
            **row_defines,  # UNIFORM_ROWS, UNIFORM_ROWS_MAX where the rows are uniform buffers
            # the lights as the compute backend specializes them: their counts (below) and grey point lights
            "GREY_POINT_LIGHTS": int(grey_point_lights(p)),
        }
        self.spec = {0: n_dir, 1: n_point}
        self._make_render_pass(W, rows)
        self._make_pipelines()
        self._record()

    def _make_render_pass(self, W, rows):
        vk, dev, h = self.ctx.vk, self.ctx.device, self._handles

        def color(fmt):
            return vk.VkAttachmentDescription(
                format=fmt, samples=vk.VK_SAMPLE_COUNT_1_BIT,
                loadOp=vk.VK_ATTACHMENT_LOAD_OP_CLEAR, storeOp=vk.VK_ATTACHMENT_STORE_OP_STORE,
                stencilLoadOp=vk.VK_ATTACHMENT_LOAD_OP_DONT_CARE, stencilStoreOp=vk.VK_ATTACHMENT_STORE_OP_DONT_CARE,
                initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED, finalLayout=vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
            )

        depth = vk.VkAttachmentDescription(
            format=vk.VK_FORMAT_D32_SFLOAT, samples=vk.VK_SAMPLE_COUNT_1_BIT,
            loadOp=vk.VK_ATTACHMENT_LOAD_OP_CLEAR, storeOp=vk.VK_ATTACHMENT_STORE_OP_DONT_CARE,
            stencilLoadOp=vk.VK_ATTACHMENT_LOAD_OP_DONT_CARE, stencilStoreOp=vk.VK_ATTACHMENT_STORE_OP_DONT_CARE,
            initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED,
            finalLayout=vk.VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        )
        attachments = [color(self.color.format), color(self.keys.format), depth]
        color_refs = [vk.VkAttachmentReference(attachment=i, layout=vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL)
                      for i in (0, 1)]
        depth_ref = vk.VkAttachmentReference(attachment=2, layout=vk.VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
        subpass = vk.VkSubpassDescription(pipelineBindPoint=vk.VK_PIPELINE_BIND_POINT_GRAPHICS,
                                          pColorAttachments=color_refs, pDepthStencilAttachment=depth_ref)
        attach_stages = (vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | vk.VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT
                         | vk.VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT)
        attach_writes = vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | vk.VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT
        dependencies = [
            # the previous frame's copy has read the attachments before this frame clears them
            vk.VkSubpassDependency(srcSubpass=vk.VK_SUBPASS_EXTERNAL, dstSubpass=0,
                                   srcStageMask=vk.VK_PIPELINE_STAGE_TRANSFER_BIT, dstStageMask=attach_stages,
                                   srcAccessMask=0, dstAccessMask=attach_writes),
            vk.VkSubpassDependency(srcSubpass=0, dstSubpass=vk.VK_SUBPASS_EXTERNAL,
                                   srcStageMask=attach_stages, dstStageMask=vk.VK_PIPELINE_STAGE_TRANSFER_BIT,
                                   srcAccessMask=attach_writes, dstAccessMask=vk.VK_ACCESS_TRANSFER_READ_BIT),
        ]
        self.render_pass = h.add(vk.vkDestroyRenderPass, vk.vkCreateRenderPass(
            dev, vk.VkRenderPassCreateInfo(pAttachments=attachments, pSubpasses=[subpass],
                                           pDependencies=dependencies), None))
        views = [self.color.view, self.keys.view, self.depth.view]
        self.framebuffer = h.add(vk.vkDestroyFramebuffer, vk.vkCreateFramebuffer(
            dev, vk.VkFramebufferCreateInfo(renderPass=self.render_pass, pAttachments=views,
                                            width=W, height=rows, layers=1), None))

    def _make_pipelines(self):
        ctx, vk, dev, h = self.ctx, self.ctx.vk, self.ctx.device, self._handles
        stages = vk.VK_SHADER_STAGE_VERTEX_BIT | vk.VK_SHADER_STAGE_FRAGMENT_BIT
        bindings = {k: v for k, v in BINDINGS.items() if k in self.buffers}
        kind = {"storage": vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, "uniform": vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER}
        types = {n: kind[self.bindings[n]] for n in bindings.values()}
        self.descriptor_types = types  # binding -> the VkDescriptorType of the set layout and its writes
        layout_bindings = [
            vk.VkDescriptorSetLayoutBinding(binding=n, descriptorType=types[n], descriptorCount=1, stageFlags=stages)
            for n in sorted(bindings.values())
        ]
        self.set_layout = h.add(vk.vkDestroyDescriptorSetLayout, vk.vkCreateDescriptorSetLayout(
            dev, vk.VkDescriptorSetLayoutCreateInfo(pBindings=layout_bindings), None))
        push_range = vk.VkPushConstantRange(stageFlags=stages, offset=0, size=GRAPHICS_PUSH.itemsize)
        self.layout = h.add(vk.vkDestroyPipelineLayout, vk.vkCreatePipelineLayout(
            dev, vk.VkPipelineLayoutCreateInfo(pSetLayouts=[self.set_layout], pPushConstantRanges=[push_range]), None))
        self.descriptor_pool = h.add(vk.vkDestroyDescriptorPool, vk.vkCreateDescriptorPool(
            dev, vk.VkDescriptorPoolCreateInfo(maxSets=1, pPoolSizes=[
                vk.VkDescriptorPoolSize(type=t, descriptorCount=list(types.values()).count(t))
                for t in sorted(set(types.values()))]), None))
        self.set = vk.vkAllocateDescriptorSets(
            dev, vk.VkDescriptorSetAllocateInfo(descriptorPool=self.descriptor_pool, pSetLayouts=[self.set_layout]))[0]
        infos = {name: self.buffers[name].descriptor() for name in bindings}
        writes = [vk.VkWriteDescriptorSet(dstSet=self.set, dstBinding=n, descriptorType=types[n],
                                          descriptorCount=1, pBufferInfo=[infos[name]])
                  for name, n in bindings.items()]
        vk.vkUpdateDescriptorSets(dev, len(writes), writes, 0, None)

        modules = {}
        for stage in ("vert", "frag"):
            spirv = compile_glsl(f"graphics/scene.{stage}", dict(self.defines, **self.shader_defines), stage=stage,
                                 model=self.prep.lighting.glsl)
            modules[stage] = h.add(vk.vkDestroyShaderModule, vk.vkCreateShaderModule(
                dev, vk.VkShaderModuleCreateInfo(codeSize=len(spirv), pCode=spirv), None))
        keep: list = []
        spec = _spec_info(vk, self.spec, keep)
        shader_stages = [
            vk.VkPipelineShaderStageCreateInfo(stage=vk.VK_SHADER_STAGE_VERTEX_BIT, module=modules["vert"],
                                               pName="main", pSpecializationInfo=spec),
            vk.VkPipelineShaderStageCreateInfo(stage=vk.VK_SHADER_STAGE_FRAGMENT_BIT, module=modules["frag"],
                                               pName="main", pSpecializationInfo=spec),
        ]
        vertex_input = vk.VkPipelineVertexInputStateCreateInfo()
        assembly = vk.VkPipelineInputAssemblyStateCreateInfo(topology=vk.VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST)
        viewport = vk.VkPipelineViewportStateCreateInfo(viewportCount=1, scissorCount=1)
        multisample = vk.VkPipelineMultisampleStateCreateInfo(rasterizationSamples=vk.VK_SAMPLE_COUNT_1_BIT)
        depth = vk.VkPipelineDepthStencilStateCreateInfo(depthTestEnable=vk.VK_TRUE, depthWriteEnable=vk.VK_TRUE,
                                                         depthCompareOp=vk.VK_COMPARE_OP_LESS)
        all_channels = (vk.VK_COLOR_COMPONENT_R_BIT | vk.VK_COLOR_COMPONENT_G_BIT | vk.VK_COLOR_COMPONENT_B_BIT
                        | vk.VK_COLOR_COMPONENT_A_BIT)
        blend_attachments = [vk.VkPipelineColorBlendAttachmentState(blendEnable=vk.VK_FALSE, colorWriteMask=all_channels)
                             for _ in range(2)]
        blend = vk.VkPipelineColorBlendStateCreateInfo(pAttachments=blend_attachments)
        dynamic = vk.VkPipelineDynamicStateCreateInfo(
            pDynamicStates=[vk.VK_DYNAMIC_STATE_VIEWPORT, vk.VK_DYNAMIC_STATE_SCISSOR])
        self.pipelines = {}
        for two_sided in sorted({r[2] for r in self.runs}):
            raster = vk.VkPipelineRasterizationStateCreateInfo(
                polygonMode=vk.VK_POLYGON_MODE_FILL,
                cullMode=vk.VK_CULL_MODE_NONE if two_sided else vk.VK_CULL_MODE_BACK_BIT,
                # with y flipped into Vulkan's framebuffer, the scene's counter-clockwise
                # (in y-up NDC) faces have positive Vulkan area: COUNTER_CLOCKWISE
                frontFace=vk.VK_FRONT_FACE_COUNTER_CLOCKWISE, lineWidth=1.0,
            )
            info = vk.VkGraphicsPipelineCreateInfo(
                pStages=shader_stages, pVertexInputState=vertex_input, pInputAssemblyState=assembly,
                pViewportState=viewport, pRasterizationState=raster, pMultisampleState=multisample,
                pDepthStencilState=depth, pColorBlendState=blend, pDynamicState=dynamic,
                layout=self.layout, renderPass=self.render_pass, subpass=0,
            )
            pipe = vk.vkCreateGraphicsPipelines(dev, ctx.pipeline_cache, 1, [info], None)[0]
            self.pipelines[two_sided] = h.add(vk.vkDestroyPipeline, pipe)

    def _record(self):
        vk, p = self.ctx.vk, self.prep
        W, H = p.width, p.height
        bg = [float(c) for c in p.background] + [1.0]
        clears = [
            vk.VkClearValue(color=vk.VkClearColorValue(float32=bg)),
            vk.VkClearValue(color=vk.VkClearColorValue(uint32=[0xFFFFFFFF] * 4)),
            vk.VkClearValue(depthStencil=vk.VkClearDepthStencilValue(depth=1.0, stencil=0)),
        ]
        stages = vk.VK_SHADER_STAGE_VERTEX_BIT | vk.VK_SHADER_STAGE_FRAGMENT_BIT
        self.recordings = []
        for y0, rows in self.bands:
            rec = Recording(self.ctx, self.pool)
            self._owned.append(rec)
            cb = rec.cb
            rec.begin()
            rec.mark("start")
            begin = vk.VkRenderPassBeginInfo(
                renderPass=self.render_pass, framebuffer=self.framebuffer,
                renderArea=vk.VkRect2D(offset=vk.VkOffset2D(x=0, y=0), extent=vk.VkExtent2D(width=W, height=rows)),
                pClearValues=clears,
            )
            vk.vkCmdBeginRenderPass(cb, begin, vk.VK_SUBPASS_CONTENTS_INLINE)
            rec.mark("clear")
            # the whole image's viewport, shifted so that row y0 is the band's first row
            vk.vkCmdSetViewport(cb, 0, 1, [vk.VkViewport(x=0.0, y=float(-y0), width=float(W), height=float(H),
                                                           minDepth=0.0, maxDepth=1.0)])
            vk.vkCmdSetScissor(cb, 0, 1, [vk.VkRect2D(offset=vk.VkOffset2D(x=0, y=0),
                                                      extent=vk.VkExtent2D(width=W, height=rows))])
            if self.runs:
                vk.vkCmdBindDescriptorSets(cb, vk.VK_PIPELINE_BIND_POINT_GRAPHICS, self.layout, 0, 1, [self.set], 0, None)
                vk.vkCmdPushConstants(cb, self.layout, stages, 0, GRAPHICS_PUSH.itemsize, self._push)
            for start, end, two_sided in self.runs:
                vk.vkCmdBindPipeline(cb, vk.VK_PIPELINE_BIND_POINT_GRAPHICS, self.pipelines[two_sided])
                vk.vkCmdDraw(cb, 3 * (end - start), 1, 3 * start, 0)
            vk.vkCmdEndRenderPass(cb)
            rec.mark("draw")
            rec.copy_image_to_buffer(self.color, self.readback, rows)
            rec.copy_image_to_buffer(self.keys, self.key_readback, rows)
            rec.barrier()
            rec.mark("copy")
            rec.end()
            self.recordings.append(rec)

    # -- running -------------------------------------------------------------

    def run_band(self, band: int, rgba_out=None, keys_out=None):
        """Render one band; returns (y0, color (rows, W, 3) float32, keys (rows, W) uint64, ms).

        Copies unless ``rgba_out`` (rows, W, 4) and ``keys_out`` are given,
        which then receive the band. ``submit_ms`` and ``copy_ms`` then hold
        the band's host time from submit to fence and copying out of the
        mapped buffers.
        """
        y0, rows = self.bands[band]
        W = self.prep.width
        rec = self.recordings[band]
        rec.submit()
        self.submit_ms = rec.submit_ms
        ms = rec.timings()
        t0 = time.perf_counter()
        rgba = self.readback.array(np.float32, rows * W * 4).reshape(rows, W, 4)
        keys = self.key_readback.array(np.uint64, rows * W).reshape(rows, W)
        if rgba_out is None:
            rgba_out, keys_out = rgba.copy(), keys.copy()
        else:
            np.copyto(rgba_out, rgba)
            np.copyto(keys_out, keys)
        self.copy_ms = 1e3 * (time.perf_counter() - t0)
        return y0, rgba_out[:, :, :3], keys_out, ms

    def triangle_ids(self, keys: np.ndarray) -> np.ndarray:
        """Global face id per pixel from visibility keys; -1 for background."""
        out = np.full(keys.shape, -1, np.int64)
        hit = keys != EMPTY_KEY
        local = ((keys[hit] & np.uint64(0xFFFFFFFF)) >> np.uint64(2)).astype(np.int64)
        out[hit] = self.face_ids[local]
        return out

    @property
    def compiled(self) -> bool:
        return False  # its pipelines are its own

    @property
    def pass_names(self) -> list:
        return [f"draw ({'cull ' + ('none' if two else 'back')})" for two in sorted(self.pipelines)]

    @property
    def buffer_sizes(self) -> dict:
        sizes = {name: int(b.size) for name, b in self.buffers.items()}
        sizes.update(readback=int(self.readback.size), key_readback=int(self.key_readback.size))
        return sizes

    @property
    def uploaded_bytes(self) -> int:
        return sum(int(b.size) for name, b in self.buffers.items() if name in UPLOADED)

    @property
    def allocated_bytes(self) -> int:
        """Bytes of every buffer and attachment this scene holds."""
        return sum(getattr(o, "size", 0) or getattr(o, "byte_size", 0) for o in self._owned)

    def destroy(self):
        # the framebuffer and pipelines go before the images and buffers they use
        self._handles.destroy()
        for obj in reversed(self._owned):
            obj.destroy()
        self._owned = []
