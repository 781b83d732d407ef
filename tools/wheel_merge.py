"""Puts the extension of other wheels of the same package into one wheel.

    python3 tools/wheel_merge.py BASE.whl LEVEL=OTHER.whl [...] --out DIR

BASE.whl's files are kept as they are; each OTHER.whl's compiled
``hillbatch/_hillbatch*.so`` is added as
``hillbatch/_simd/LEVEL/_hillbatch*.so`` (``hillbatch/_simd.py`` loads the
widest the CPU runs), and the wheel's RECORD is written again with every
file's hash and size. The merged wheel keeps BASE.whl's name.
"""

from __future__ import annotations

import argparse
import base64
import hashlib
import os
import sys
import zipfile


def _record_line(name: str, data: bytes) -> str:
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=")
    return f"{name},sha256={digest.decode()},{len(data)}"


def _extension(whl: zipfile.ZipFile) -> zipfile.ZipInfo:
    found = [
        i
        for i in whl.infolist()
        if i.filename.startswith("hillbatch/_hillbatch.") and i.filename.endswith(".so")
    ]
    if len(found) != 1:
        raise SystemExit(f"{whl.filename}: expected one hillbatch/_hillbatch*.so, found {len(found)}")
    return found[0]


def merge(base: str, others: list[tuple[str, str]], out_dir: str) -> str:
    os.makedirs(out_dir, exist_ok=True)
    out = os.path.join(out_dir, os.path.basename(base))
    if os.path.abspath(out) == os.path.abspath(base):
        raise SystemExit("--out must not be the base wheel's folder")
    files: list[tuple[zipfile.ZipInfo, bytes]] = []
    record_name = None
    with zipfile.ZipFile(base) as b:
        for info in b.infolist():
            if info.filename.endswith(".dist-info/RECORD"):
                record_name = info.filename
                continue
            files.append((info, b.read(info)))
    if record_name is None:
        raise SystemExit(f"{base}: no .dist-info/RECORD")
    for level, path in others:
        with zipfile.ZipFile(path) as o:
            ext = _extension(o)
            info = zipfile.ZipInfo(
                f"hillbatch/_simd/{level}/{os.path.basename(ext.filename)}", ext.date_time
            )
            info.external_attr = ext.external_attr
            info.compress_type = zipfile.ZIP_DEFLATED
            files.append((info, o.read(ext)))
    record = [_record_line(i.filename, data) for i, data in files]
    record.append(f"{record_name},,")
    with zipfile.ZipFile(out + ".part", "w", zipfile.ZIP_DEFLATED) as w:
        for info, data in files:
            w.writestr(info, data)
        w.writestr(record_name, "\n".join(record) + "\n")
    os.replace(out + ".part", out)
    return out


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("base")
    ap.add_argument("others", nargs="+", metavar="LEVEL=WHEEL")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    others = []
    for o in a.others:
        level, sep, path = o.partition("=")
        if not sep or not level or not path:
            raise SystemExit(f"{o!r}: expected LEVEL=WHEEL")
        others.append((level, path))
    print(merge(a.base, others, a.out))


if __name__ == "__main__":
    main(sys.argv[1:])
