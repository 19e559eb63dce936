"""A compute pass: one shader variant, its descriptor set and its pipeline.

A pass declares its bindings as ``{binding: kind}`` with kind ``"storage"``,
``"uniform"``, ``"image"``, ``"texel"`` (storage texel buffer) or
``"sampled"`` (uniform texel buffer, read with texelFetch); ``bind()`` points them at buffers and images.
Per-scene counts enter as specialization constants (``spec``), the shape of
the code as ``#define``s, per-dispatch values as push constants.
"""

from __future__ import annotations

import hashlib
import struct

from polyshade.gpu.shaders import compile_glsl


class ComputePass:
    def __init__(self, ctx, shader: str, *, bindings: dict, defines: dict | None = None,
                 push_size: int = 0, spec: dict | None = None, name: str = "", sets: int = 1, model=None):
        vk = ctx.vk
        self.ctx, self.name, self.shader = ctx, name or shader, shader
        self.bindings = dict(bindings)
        self.push_size = push_size
        spirv = compile_glsl(shader, defines, model=model)
        dev = ctx.device
        kinds = {
            "storage": vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
            "uniform": vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER,
            "image": vk.VK_DESCRIPTOR_TYPE_STORAGE_IMAGE,
            "texel": vk.VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER,
            "sampled": vk.VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
        }
        self._types = {b: kinds[k] for b, k in self.bindings.items()}
        # passes of the same variant (scenes that differ only in their data: the frames of an
        # animation) share one pipeline, made once: lavapipe compiles at pipeline creation
        self._key = (hashlib.sha256(bytes(spirv)).hexdigest(), tuple(sorted(self.bindings.items())), push_size,
                     tuple(sorted((spec or {}).items())))
        shared = _shared(ctx)
        self.reused = self._key in shared  # made (and compiled) already, for another scene of the variant
        if self._key in shared:
            entry = shared[self._key]
        else:
            entry = shared[self._key] = self._make(ctx, spirv, push_size, spec)
        entry[4] += 1
        self.set_layout, self.layout, self.module, self.pipeline = entry[:4]
        # one descriptor set per chunk of the scene (a chunk's own buffers)
        pool_sizes = {}
        for t in self._types.values():
            pool_sizes[t] = pool_sizes.get(t, 0) + sets
        self.pool = vk.vkCreateDescriptorPool(
            dev,
            vk.VkDescriptorPoolCreateInfo(
                maxSets=sets,
                pPoolSizes=[vk.VkDescriptorPoolSize(type=t, descriptorCount=n) for t, n in pool_sizes.items()],
            ),
            None,
        )
        self.sets = list(vk.vkAllocateDescriptorSets(
            dev, vk.VkDescriptorSetAllocateInfo(descriptorPool=self.pool, pSetLayouts=[self.set_layout] * sets)
        ))
        self.set = self.sets[0]

    def _make(self, ctx, spirv, push_size, spec) -> list:
        """[set layout, pipeline layout, shader module, pipeline, users] of this pass's variant."""
        vk, dev = ctx.vk, ctx.device
        layout_bindings = [
            vk.VkDescriptorSetLayoutBinding(
                binding=b, descriptorType=t, descriptorCount=1, stageFlags=vk.VK_SHADER_STAGE_COMPUTE_BIT
            )
            for b, t in sorted(self._types.items())
        ]
        set_layout = vk.vkCreateDescriptorSetLayout(
            dev, vk.VkDescriptorSetLayoutCreateInfo(pBindings=layout_bindings), None
        )
        ranges = (
            [vk.VkPushConstantRange(stageFlags=vk.VK_SHADER_STAGE_COMPUTE_BIT, offset=0, size=push_size)]
            if push_size
            else []
        )
        layout = vk.vkCreatePipelineLayout(
            dev, vk.VkPipelineLayoutCreateInfo(pSetLayouts=[set_layout], pPushConstantRanges=ranges), None
        )
        module = vk.vkCreateShaderModule(
            dev, vk.VkShaderModuleCreateInfo(codeSize=len(spirv), pCode=spirv), None
        )
        spec_info = None
        spec = spec or {}
        if spec:
            entries, data = [], b""
            for i, (cid, value) in enumerate(sorted(spec.items())):
                fmt = "f" if isinstance(value, float) else ("?" if isinstance(value, bool) else "I")
                raw = struct.pack("<I", int(value)) if fmt == "?" else struct.pack("<" + fmt, value)
                entries.append(vk.VkSpecializationMapEntry(constantID=cid, offset=4 * i, size=4))
                data += raw
            spec_data = vk.ffi.new("char[]", data)  # must stay alive until pipeline creation returns
            spec_info = vk.VkSpecializationInfo(
                pMapEntries=entries, dataSize=len(data), pData=spec_data
            )
        stage = vk.VkPipelineShaderStageCreateInfo(
            stage=vk.VK_SHADER_STAGE_COMPUTE_BIT, module=module, pName="main",
            pSpecializationInfo=spec_info,
        )
        info = vk.VkComputePipelineCreateInfo(stage=stage, layout=layout)
        pipeline = vk.vkCreateComputePipelines(dev, ctx.pipeline_cache, 1, [info], None)[0]
        return [set_layout, layout, module, pipeline, 0]

    def bind(self, resources: dict, index: int = 0):
        """Point each binding of set ``index`` at a Buffer or StorageImage (``{binding: resource}``)."""
        vk = self.ctx.vk
        missing = set(self.bindings) - set(resources)
        if missing:
            raise ValueError(f"{self.name}: bindings {sorted(missing)} not given")
        writes, keep = [], []
        dst = self.sets[index]
        for b, res in sorted(resources.items()):
            t = self._types[b]
            if t in (vk.VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER, vk.VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER):
                view = res.texel_view(res.texel_format or vk.VK_FORMAT_R32G32B32A32_SFLOAT)
                keep.append(view)
                writes.append(vk.VkWriteDescriptorSet(dstSet=dst, dstBinding=b, descriptorType=t,
                                                      descriptorCount=1, pTexelBufferView=[view]))
                continue
            desc = res.descriptor()
            keep.append(desc)
            if t == vk.VK_DESCRIPTOR_TYPE_STORAGE_IMAGE:
                writes.append(vk.VkWriteDescriptorSet(dstSet=dst, dstBinding=b, descriptorType=t,
                                                      descriptorCount=1, pImageInfo=[desc]))
            else:
                writes.append(vk.VkWriteDescriptorSet(dstSet=dst, dstBinding=b, descriptorType=t,
                                                      descriptorCount=1, pBufferInfo=[desc]))
        vk.vkUpdateDescriptorSets(self.ctx.device, len(writes), writes, 0, None)

    def destroy(self):
        if self.pipeline is None:
            return
        vk, dev = self.ctx.vk, self.ctx.device
        vk.vkDestroyDescriptorPool(dev, self.pool, None)
        shared = _shared(self.ctx)
        entry = shared[self._key]
        entry[4] -= 1
        if entry[4] == 0:  # the variant's last pass
            del shared[self._key]
            vk.vkDestroyPipeline(dev, self.pipeline, None)
            vk.vkDestroyShaderModule(dev, self.module, None)
            vk.vkDestroyPipelineLayout(dev, self.layout, None)
            vk.vkDestroyDescriptorSetLayout(dev, self.set_layout, None)
        self.pipeline = None


def _shared(ctx) -> dict:
    """The context's pipelines in use, by variant: {key: [set layout, layout, module, pipeline, users]}."""
    if not hasattr(ctx, "_shared_pipelines"):
        ctx._shared_pipelines = {}
    return ctx._shared_pipelines
