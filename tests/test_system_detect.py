"""The detector that decides whether the headless-viewer tests can run here."""

from __future__ import annotations

import json
import os

from .system import VULKAN_PACKAGE, vulkan_missing


def test_a_driver_manifest_without_its_library_is_no_driver(tmp_path, monkeypatch):
    manifest = tmp_path / "broken_icd.json"
    manifest.write_text(json.dumps({"file_format_version": "1.0.0", "ICD": {
        "library_path": str(tmp_path / "libvulkan_nothing.so"), "api_version": "1.3.0"}}))
    monkeypatch.setenv("VK_ICD_FILENAMES", str(manifest))
    reason = vulkan_missing()
    assert reason is not None and VULKAN_PACKAGE in reason


def test_ci_has_the_vulkan_driver():
    """.ci/run installs the driver: under CI the viewer tests must run, not skip."""
    if not os.environ.get("CI"):
        import pytest

        pytest.skip(f"only required under CI; here: {vulkan_missing() or 'present'}")
    assert vulkan_missing() is None
