"""The Vulkan instance, the chosen physical device and its one compute queue.

No window system is touched: the instance enables only debug utils (when
validation is on) and the device only compute. lavapipe is the default
device; another is chosen by a case-insensitive substring of its name
(``device=`` argument, ``--device`` or ``POLYSHADE_DEVICE``).
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
from dataclasses import dataclass

from polyshade.errors import DeviceError, ValidationError
from polyshade.gpu.memory import mapping_is_file
from polyshade.gpu.cache import cache_dir, notice, unwrap_pipeline_cache, wrap_pipeline_cache, write_entry
from polyshade.gpu.objects import CountingVk

VALIDATION_LAYER = "VK_LAYER_KHRONOS_validation"
DEFAULT_DEVICE = "llvmpipe"


_counting = None


def _vk():
    """The ``vulkan`` binding, seen through polyshade.gpu.objects' counters of made and destroyed objects."""
    global _counting
    if _counting is None:
        try:
            import vulkan
        except OSError as exc:  # the binding dlopens libvulkan.so.1 on import
            raise DeviceError(
                f"cannot load the Vulkan loader ({exc}); install the Debian package libvulkan1"
            ) from None
        _counting = CountingVk(vulkan)
    return _counting


@dataclass(frozen=True)
class DeviceInfo:
    """What a physical device offers that polyshade cares about."""

    index: int
    name: str
    type: str
    api_version: str
    driver_version: int
    float64: bool
    float16: bool
    int64_atomics: bool
    max_storage_buffer_range: int
    max_workgroup_count: tuple
    timestamp_period_ns: float
    driver: str = ""  # e.g. "llvmpipe: Mesa 22.3.6 (LLVM 15.0.6)"
    max_texel_buffer_elements: int = 65536  # the Vulkan minimum, where a device was described without it
    max_uniform_buffer_range: int = 16384  # the Vulkan minimum, likewise

    @property
    def mesa_major(self) -> int:
        """The major number of the Mesa release the driver comes from (22 for "llvmpipe: Mesa 22.3.6
        (LLVM 15.0.6)"), 0 where the driver is not Mesa's."""
        m = re.search(r"\bMesa (\d+)\.", self.driver)
        return int(m.group(1)) if m else 0


_TYPES = {0: "other", 1: "integrated", 2: "discrete", 3: "virtual", 4: "cpu"}


def _version(v: int) -> str:
    return f"{v >> 22}.{(v >> 12) & 0x3FF}.{v & 0xFFF}"


def _make_instance(vk, layers, extensions, next_chain=None):
    app = vk.VkApplicationInfo(
        pApplicationName="polyshade",
        applicationVersion=1,
        pEngineName="polyshade",
        engineVersion=1,
        apiVersion=vk.VK_MAKE_VERSION(1, 2, 0),
    )
    info = vk.VkInstanceCreateInfo(
        pNext=next_chain if next_chain is not None else vk.ffi.NULL,
        pApplicationInfo=app,
        ppEnabledLayerNames=layers,
        ppEnabledExtensionNames=extensions,
    )
    try:
        return vk.vkCreateInstance(info, None)
    except vk.VkErrorIncompatibleDriver:
        raise DeviceError(
            "no Vulkan driver found; install the Debian package mesa-vulkan-drivers"
        ) from None


def _describe(vk, index, physical) -> DeviceInfo:
    props = vk.vkGetPhysicalDeviceProperties(physical)
    p12 = vk.VkPhysicalDeviceVulkan12Properties()
    vk.vkGetPhysicalDeviceProperties2(physical, vk.VkPhysicalDeviceProperties2(pNext=p12))
    f12 = vk.VkPhysicalDeviceVulkan12Features()
    feats = vk.VkPhysicalDeviceFeatures2(pNext=f12)
    vk.vkGetPhysicalDeviceFeatures2(physical, feats)
    limits = props.limits
    return DeviceInfo(
        index=index,
        name=str(props.deviceName),
        type=_TYPES.get(props.deviceType, "other"),
        api_version=_version(props.apiVersion),
        driver_version=props.driverVersion,
        float64=bool(feats.features.shaderFloat64),
        float16=bool(f12.shaderFloat16),
        int64_atomics=bool(f12.shaderBufferInt64Atomics),
        max_storage_buffer_range=int(limits.maxStorageBufferRange),
        max_workgroup_count=tuple(limits.maxComputeWorkGroupCount),
        timestamp_period_ns=float(limits.timestampPeriod),
        max_texel_buffer_elements=int(limits.maxTexelBufferElements),
        max_uniform_buffer_range=int(limits.maxUniformBufferRange),
        driver=f"{vk.ffi.string(p12.driverName).decode()}: {vk.ffi.string(p12.driverInfo).decode()}",
    )


def list_devices() -> list[DeviceInfo]:
    """Every Vulkan physical device, in the loader's order."""
    vk = _vk()
    instance = _make_instance(vk, [], [])
    try:
        return [_describe(vk, i, p) for i, p in enumerate(vk.vkEnumeratePhysicalDevices(instance))]
    finally:
        vk.vkDestroyInstance(instance, None)


def validation_requested() -> bool:
    return os.environ.get("POLYSHADE_VALIDATION", "") not in ("", "0")


def sync_validation_requested() -> bool:
    """POLYSHADE_VALIDATION=sync: the layer's synchronization validation too (hazards between commands)."""
    return os.environ.get("POLYSHADE_VALIDATION", "") == "sync"


class Context:
    """Instance + device + compute queue; the one factory for Vulkan handles.

    ``validation=True`` enables the Khronos validation layer and collects
    every message it emits; ``check_validation()`` raises them.
    """

    def __init__(self, device: str | None = None, validation: bool | None = None):
        # Mesa's own shader cache goes beside polyshade's SPIR-V cache (it is
        # read when the driver loads, so before the instance exists)
        os.environ.setdefault("MESA_SHADER_CACHE_DIR", str(cache_dir() / "mesa"))
        self.vk = vk = _vk()
        self._closed = False
        self.messages: list[str] = []
        self.validation = validation_requested() if validation is None else validation
        layers, extensions = [], []
        if self.validation:
            available = {str(p.layerName) for p in vk.vkEnumerateInstanceLayerProperties()}
            if VALIDATION_LAYER not in available:
                raise DeviceError(
                    "the Khronos validation layer is missing; install the Debian package vulkan-validationlayers"
                )
            layers = [VALIDATION_LAYER]
            extensions = [vk.VK_EXT_DEBUG_UTILS_EXTENSION_NAME]
        features = None
        if self.validation and sync_validation_requested():
            # VK_EXT_validation_features in the pNext chain of the instance
            self._sync_enables = [vk.VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT]
            extensions = extensions + [vk.VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME]
            self._sync_settings = vk.ffi.NULL
            layer_exts = {str(e.extensionName) for e in vk.vkEnumerateInstanceExtensionProperties(VALIDATION_LAYER)}
            if "VK_EXT_layer_settings" in layer_exts:
                # layers of Vulkan SDK 1.4 (Debian 13) report a hazard between two dispatches on a
                # storage buffer only with this setting on (what the shaders read and write, from
                # their SPIR-V); those of SDK 1.3 (Debian 12) always did and have no such setting
                # every part of the chain lives on self until the instance is made
                self._sync_true = vk.ffi.new("VkBool32[1]", [1])
                self._sync_setting = [vk.VkLayerSettingEXT(
                    pLayerName=VALIDATION_LAYER, pSettingName="syncval_shader_accesses_heuristic",
                    type=vk.VK_LAYER_SETTING_TYPE_BOOL32_EXT, valueCount=1, pValues=self._sync_true)]
                self._sync_settings = vk.VkLayerSettingsCreateInfoEXT(pSettings=self._sync_setting)
                extensions = extensions + ["VK_EXT_layer_settings"]
            features = vk.VkValidationFeaturesEXT(pNext=self._sync_settings, pEnabledValidationFeatures=self._sync_enables)
        self.instance = _make_instance(vk, layers, extensions, features)
        self._messenger = None
        if self.validation:
            self._install_messenger()
        try:
            self._pick_device(device if device is not None else os.environ.get("POLYSHADE_DEVICE"))
        except Exception:
            self.close()
            raise

    # -- setup ------------------------------------------------------------

    def _install_messenger(self):
        vk = self.vk
        sev = (
            vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT
            | vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT
        )
        kinds = (
            vk.VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT
            | vk.VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT
            | vk.VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT
        )

        def on_message(severity, kind, data, user):
            text = vk.ffi.string(data.pMessage).decode(errors="replace")
            # the layer of Vulkan SDK 1.3 writes "[ VUID-... ]" into the text, later ones give the
            # id apart (pMessageIdName) and the text alone: each message names its id either way
            name = vk.ffi.string(data.pMessageIdName).decode(errors="replace") if data.pMessageIdName else ""
            if name and name not in text:
                text = f"[ {name} ] {text}"
            self.messages.append(text)
            return 0

        # the callback object must outlive the messenger, so it lives on self
        self._callback = on_message
        info = vk.VkDebugUtilsMessengerCreateInfoEXT(
            messageSeverity=sev, messageType=kinds, pfnUserCallback=on_message
        )
        create = vk.vkGetInstanceProcAddr(self.instance, "vkCreateDebugUtilsMessengerEXT")
        self._destroy_messenger = vk.vkGetInstanceProcAddr(self.instance, "vkDestroyDebugUtilsMessengerEXT")
        self._messenger = create(self.instance, info, None)

    def _pick_device(self, wanted: str | None):
        vk = self.vk
        physicals = list(vk.vkEnumeratePhysicalDevices(self.instance))
        infos = [_describe(vk, i, p) for i, p in enumerate(physicals)]
        if not infos:
            raise DeviceError("no Vulkan device found; install the Debian package mesa-vulkan-drivers")
        key = (wanted or DEFAULT_DEVICE).lower()
        matches = [i for i in infos if key in i.name.lower()]
        if not matches:
            if wanted:
                names = ", ".join(i.name for i in infos)
                raise DeviceError(f"no Vulkan device matches {wanted!r}; available: {names}")
            matches = infos[:1]
        self.info = infos[matches[0].index]
        self.physical = physicals[self.info.index]
        if not self.info.int64_atomics:
            raise DeviceError(f"{self.info.name} lacks 64-bit buffer atomics (shaderBufferInt64Atomics)")

        families = vk.vkGetPhysicalDeviceQueueFamilyProperties(self.physical)
        family = next(
            (i for i, f in enumerate(families) if f.queueFlags & vk.VK_QUEUE_COMPUTE_BIT), None
        )
        if family is None:
            raise DeviceError(f"{self.info.name} has no compute queue")
        self.queue_family = family
        self.timestamp_bits = families[family].timestampValidBits

        f12 = vk.VkPhysicalDeviceVulkan12Features(
            shaderBufferInt64Atomics=vk.VK_TRUE,
            shaderFloat16=vk.VK_TRUE if self.info.float16 else vk.VK_FALSE,
        )
        f11 = vk.VkPhysicalDeviceVulkan11Features(pNext=f12)
        base = vk.VkPhysicalDeviceFeatures(
            shaderFloat64=vk.VK_TRUE if self.info.float64 else vk.VK_FALSE,
            shaderInt64=vk.VK_TRUE,
        )
        features = vk.VkPhysicalDeviceFeatures2(pNext=f11, features=base)
        queue_info = vk.VkDeviceQueueCreateInfo(queueFamilyIndex=family, queueCount=1, pQueuePriorities=[1.0])
        info = vk.VkDeviceCreateInfo(pNext=features, pQueueCreateInfos=[queue_info])
        self.device = vk.vkCreateDevice(self.physical, info, None)
        self.queue = vk.vkGetDeviceQueue(self.device, family, 0)
        self._open_pipeline_cache()
        mem = vk.vkGetPhysicalDeviceMemoryProperties(self.physical)
        self.memory_types = [
            (mem.memoryTypes[i].propertyFlags, mem.memoryTypes[i].heapIndex) for i in range(mem.memoryTypeCount)
        ]

    def _pipeline_cache_path(self):
        tag = hashlib.sha256(f"{self.info.name}|{self.info.driver_version}".encode()).hexdigest()[:16]
        return cache_dir() / f"pipelines-{tag}.bin"

    def _open_pipeline_cache(self):
        """A VkPipelineCache primed from disk, so pipeline creation is paid once per machine.

        The file is checked first (our checksum trailer, then Vulkan's header
        against this device: polyshade.gpu.cache.unwrap_pipeline_cache); one
        that fails is not given to the driver, and is replaced at close.
        """
        vk = self.vk
        path = self._pipeline_cache_path()
        data = b""
        try:
            blob = path.read_bytes()
        except FileNotFoundError:
            blob = None  # a cold cache
        except OSError as exc:
            notice("pipelines", f"pipeline cache {path} unreadable ({exc.strerror}); starting an empty one")
            blob = None
        if blob is not None:
            props = vk.vkGetPhysicalDeviceProperties(self.physical)
            uuid = bytes(vk.ffi.buffer(props.pipelineCacheUUID))
            data, why = unwrap_pipeline_cache(blob, props.vendorID, props.deviceID, uuid)
            if why is not None:
                notice("pipelines", f"pipeline cache {path} refused ({why}); starting an empty one")
        if data:
            self._cache_seed = vk.ffi.new("char[]", data)
            info = vk.VkPipelineCacheCreateInfo(initialDataSize=len(data), pInitialData=self._cache_seed)
        else:
            info = vk.VkPipelineCacheCreateInfo()
        self.pipeline_cache = vk.vkCreatePipelineCache(self.device, info, None)

    def _save_pipeline_cache(self):
        vk = self.vk
        size = vk.ffi.new("size_t*")
        # the binding has no wrapper for this call; its cffi lib does
        vk.lib.vkGetPipelineCacheData(self.device, self.pipeline_cache, size, vk.ffi.NULL)
        buf = vk.ffi.new("char[]", size[0])
        vk.lib.vkGetPipelineCacheData(self.device, self.pipeline_cache, size, buf)
        # a cache folder that cannot be written costs speed, not correctness (one line, then on)
        write_entry(self._pipeline_cache_path(), wrap_pipeline_cache(vk.ffi.buffer(buf, size[0])[:]))

    # -- use ----------------------------------------------------------------

    def memory_type(self, type_bits: int, want: int) -> int:
        """Index of the first memory type allowed by ``type_bits`` with all ``want`` flags."""
        for i, (flags, _heap) in enumerate(self.memory_types):
            if type_bits & (1 << i) and (flags & want) == want:
                return i
        raise DeviceError(f"{self.info.name} has no host-visible memory for a buffer")

    @functools.cached_property
    def memory_in_files(self) -> bool:
        """Whether the driver keeps device memory in files (lavapipe on Mesa 25 does: memory files;
        on Mesa 22.3 it does not), found once by mapping a small allocation and looking it up in
        /proc/self/maps (polyshade.gpu.memory.mapping_is_file); its page is never touched."""
        vk = self.vk
        want = vk.VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | vk.VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
        memory = vk.vkAllocateMemory(
            self.device, vk.VkMemoryAllocateInfo(allocationSize=4096, memoryTypeIndex=self.memory_type(~0, want)), None
        )
        try:
            mapped = vk.vkMapMemory(self.device, memory, 0, 4096, 0)
            try:
                return mapping_is_file(int(vk.ffi.cast("uintptr_t", vk.ffi.from_buffer(mapped))))
            finally:
                vk.vkUnmapMemory(self.device, memory)
        finally:
            vk.vkFreeMemory(self.device, memory, None)

    def check_validation(self):
        """Raise every validation message collected since the last check."""
        if self.messages:
            messages, self.messages = self.messages, []
            raise ValidationError(messages)

    def wait_idle(self):
        self.vk.vkDeviceWaitIdle(self.device)

    def close(self):
        if self._closed:
            return
        self._closed = True
        vk = self.vk
        if getattr(self, "device", None) is not None:
            vk.vkDeviceWaitIdle(self.device)
            if getattr(self, "pipeline_cache", None) is not None:
                self._save_pipeline_cache()
                vk.vkDestroyPipelineCache(self.device, self.pipeline_cache, None)
            vk.vkDestroyDevice(self.device, None)
            self.device = None
        if self._messenger is not None:
            self._destroy_messenger(self.instance, self._messenger, None)
            self._messenger = None
        vk.vkDestroyInstance(self.instance, None)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
