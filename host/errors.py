"""Errors that reach the user as one line and an exit status.

InputError (exit 2): something the user gave is wrong (scene file, mesh,
option). LimitError (exit 2): a limit the process runs under stops the
render (a file size limit smaller than the device memory it needs, where the
driver keeps that memory in files). DeviceError (exit 3): the Vulkan device, driver, validation layer
or shader compiler failed. The command line prints ``polyshade: <message>``
and never a traceback for either.
"""


class PolyshadeError(Exception):
    """Base class; ``exit_status`` is what the command line returns."""

    exit_status = 1


class InputError(PolyshadeError, ValueError):
    """Bad user input: the message names the key, file or value at fault."""

    exit_status = 2


class LimitError(PolyshadeError):
    """A limit the process runs under (``ulimit -f``) stops the render; the message names it and the size."""

    exit_status = 2


class DeviceError(PolyshadeError, RuntimeError):
    """Vulkan, driver, validation or shader-compiler failure."""

    exit_status = 3


class ShaderCompileError(DeviceError):
    """glslangValidator rejected a shader; the message has file:line: text."""


class ModelCompileError(ShaderCompileError, InputError):
    """A user's lighting model does not compile: bad input (exit 2); the message names their file and line."""

    exit_status = 2


class ValidationError(DeviceError):
    """The Khronos validation layer reported messages during a render."""

    def __init__(self, messages):
        self.messages = list(messages)
        first = self.messages[0] if self.messages else "?"
        super().__init__(
            f"{len(self.messages)} Vulkan validation message(s); first: {first}"
        )
