#!/usr/bin/env python3
"""Build the installable zip of the slicerig Blender add-on.

    python3 blender_addon/build_zip.py [-o OUT.zip] [--binary PATH]

The zip holds one folder, slicerig/, with blender_manifest.toml and __init__.py (bl_info),
so the same file installs both as an extension (Edit > Preferences > Get Extensions >
Install from Disk, Blender 4.2+) and as a classic add-on (Preferences > Add-ons > Install).
With --binary, the slicerig program is packed next to the add-on, where it is found
when no path is set and slicerig is not on PATH; the manifest then names the platform.

Default output: target/slicerig-blender-<version>.zip beside this folder.
Uses only the Python standard library.
"""

from __future__ import annotations

import argparse
import platform
import re
import sys
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
PACKAGE = "slicerig"
# What goes into the zip: the add-on's modules and its manifest (not this script).
FILES = ("__init__.py", "binary.py", "build.py", "glb.py", "blender_manifest.toml")


def manifest_version(text: str) -> str:
    match = re.search(r'^version\s*=\s*"([^"]+)"', text, re.M)
    if not match:
        raise SystemExit("build_zip: no version in blender_manifest.toml")
    return match.group(1)


def host_platform() -> str:
    system = {"linux": "linux", "darwin": "macos", "win32": "windows"}.get(sys.platform)
    machine = platform.machine().lower()
    arch = "arm64" if machine in ("arm64", "aarch64") else "x64"
    if system is None:
        raise SystemExit(f"build_zip: unknown platform {sys.platform}")
    return f"{system}-{arch}"


def build(out: Path | None = None, binary: Path | None = None) -> Path:
    manifest = (HERE / "blender_manifest.toml").read_text(encoding="utf-8")
    version = manifest_version(manifest)
    out = HERE.parent / "target" / f"slicerig-blender-{version}.zip" if out is None else Path(out)
    binary = Path(binary) if binary is not None else None
    out.parent.mkdir(parents=True, exist_ok=True)
    if binary is not None:
        if not binary.is_file():
            raise SystemExit(f"build_zip: {binary} is not a file")
        # A bundled executable is platform specific: say so in the manifest (a top-level
        # key, so it goes before the first table).
        line = f'platforms = ["{host_platform()}"]\n\n'
        manifest = manifest.replace("[permissions]", line + "[permissions]", 1) if "[permissions]" in manifest else manifest + line
    tmp = out.with_suffix(".zip.part")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for name in FILES:
            if name == "blender_manifest.toml":
                zf.writestr(f"{PACKAGE}/{name}", manifest)
            else:
                zf.write(HERE / name, f"{PACKAGE}/{name}")
        if binary is not None:
            exe = "slicerig.exe" if binary.suffix.lower() == ".exe" else "slicerig"
            info = zipfile.ZipInfo(f"{PACKAGE}/{exe}")
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o100755 & 0xFFFF) << 16
            zf.writestr(info, binary.read_bytes())
    tmp.replace(out)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-o", "--output", type=Path, help="zip to write")
    parser.add_argument("--binary", type=Path, help="slicerig executable to pack next to the add-on")
    args = parser.parse_args(argv)
    out = build(args.output, args.binary)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
