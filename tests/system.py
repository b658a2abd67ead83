"""System components some tests need, detected before anything is started.

The headless rerun viewer renders with a Vulkan software driver. Without one it still
opens its port and only then panics ("No graphics adapter was found"), so a test that
waits for the port cannot tell; the driver is looked for up front instead: the Vulkan
loader library and at least one installable client driver (ICD) manifest whose library
exists, which is what the loader itself searches.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import json
import os
import signal
from pathlib import Path

VULKAN_PACKAGE = "mesa-vulkan-drivers"
#: where the Vulkan loader looks for ICD manifests on Linux (plus VK_ICD_FILENAMES)
ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")


def _icd_manifests() -> list[Path]:
    named = os.environ.get("VK_ICD_FILENAMES") or os.environ.get("VK_DRIVER_FILES")
    if named:
        return [Path(p) for p in named.split(os.pathsep) if p]
    return sorted(p for d in ICD_DIRS for p in Path(d).glob("*.json"))


def _driver_library_exists(manifest: Path) -> bool:
    try:
        library = json.loads(manifest.read_text())["ICD"]["library_path"]
    except (OSError, ValueError, KeyError, TypeError):
        return False
    if "/" not in library:  # a bare soname: the dynamic linker finds it
        try:
            ctypes.CDLL(library)
        except OSError:
            return False
        return True
    path = Path(library)
    return (path if path.is_absolute() else manifest.parent / path).exists()


def vulkan_missing() -> str | None:
    """Why the headless viewer cannot render here, naming the package to install; None if
    a Vulkan loader and a driver are present."""
    hint = f"install Debian's {VULKAN_PACKAGE} (a Vulkan software driver)"
    loader = ctypes.util.find_library("vulkan")
    if loader is None:
        return f"no Vulkan loader (libvulkan.so.1) for the headless rerun viewer: {hint}"
    try:
        ctypes.CDLL(loader)
    except OSError as exc:
        return f"the Vulkan loader {loader} does not load ({exc}): {hint}"
    manifests = _icd_manifests()
    if not any(_driver_library_exists(m) for m in manifests):
        named = os.environ.get("VK_ICD_FILENAMES") or os.environ.get("VK_DRIVER_FILES")
        where = f"the manifests VK_ICD_FILENAMES names: {named}" if named else ", ".join(ICD_DIRS)
        return f"no Vulkan driver for the headless rerun viewer (no driver in {where}): {hint}"
    return None


def default_signals() -> None:
    """``preexec_fn`` for a child a test will signal: SIGINT and SIGTERM at their defaults,
    as a terminal starts a program. A test run started in the background (``cmd &`` in a
    script) ignores SIGINT, children inherit that, and cambrain keeps a signal that was
    ignored when it started ignored, so a test's Ctrl-C would not arrive."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
