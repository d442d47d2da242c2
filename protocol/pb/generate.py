"""Regenerates the ``*_pb2.py`` modules beside the ``.proto`` files with grpcio-tools'
protoc: ``python -m mi20.protocol.pb.generate`` (or ``python protocol/pb/generate.py``).
The modules are committed; a test checks that they match what protoc makes now."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
PACKAGE = Path("mi20", "protocol", "pb")  # the import path the .proto files use


def generate(out: Path) -> list[Path]:
    """Compile every .proto file here into ``out`` (a folder); the modules written."""
    from grpc_tools import protoc  # a development tool: the test extras install it

    with tempfile.TemporaryDirectory() as root:
        tree = Path(root) / PACKAGE
        tree.parent.mkdir(parents=True)
        tree.symlink_to(HERE, target_is_directory=True)
        protos = sorted(str(PACKAGE / p.name) for p in HERE.glob("*.proto"))
        with tempfile.TemporaryDirectory() as made:
            code = protoc.main(["protoc", f"-I{root}", f"--python_out={made}", *protos])
            if code != 0:
                raise RuntimeError(f"protoc failed with exit code {code}")
            written = []
            for module in sorted((Path(made) / PACKAGE).glob("*_pb2.py")):
                target = out / module.name
                target.write_bytes(module.read_bytes())
                written.append(target)
    return written


if __name__ == "__main__":
    for path in generate(HERE if len(sys.argv) < 2 else Path(sys.argv[1])):
        print(path)
