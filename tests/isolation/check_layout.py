#!/usr/bin/env python3
"""The source tree's layering (docs/README.md, "Layout"): no part includes a part above it.

Usage: check_layout.py SOURCE_DIR

Every quoted #include of every C++ file in the tree names the part it comes from, by its
include path: "pong/client/..." is the client library's public headers, "client/src/..." its
internals, "server/..." the server, and so on. Each part may include only the parts RULES lists
for it. A part the table does not know fails too, so a new folder is placed in the picture
before it is used. Prints one line per offending include and a summary; exits 1 on any.
"""
import pathlib
import re
import sys

# Source folder -> the part its files belong to, longest prefix first. An internal header is
# included by its path from the source root, so the same table places it.
PARTS_BY_FOLDER = [
    ("common/", "common"),
    ("metrics/", "metrics"),
    ("proto/", "proto"),
    ("keys/", "keys"),
    ("client/include/", "client-api"),
    ("client/src/", "client-lib"),
    ("client/embedding/", "client-embedding"),
    ("client/flags/", "client-flags"),
    ("client/python/", "client-python"),
    ("client/view/", "client-view"),
    ("client/conformance/", "client-conformance"),
    ("server/world/", "world"),
    ("server/", "server"),
    ("embedded/", "embedded"),
    ("web/", "web"),
    ("dataset/", "dataset"),
    ("agent/", "agent"),
    ("bench/", "bench"),
    ("tests/", "tests"),
]

# Include-path prefix -> part: the installed <pong/...> headers (and the generated messages),
# then every internal path as PARTS_BY_FOLDER places it.
PARTS_BY_INCLUDE = [
    ("pong/common/", "common"),
    ("pong/v1/", "proto"),
    ("pong/telemetry/", "proto"),
    ("pong/keys/", "keys"),
    ("pong/client/", "client-api"),
] + PARTS_BY_FOLDER

BASE = {"common", "proto"}
CLIENT = BASE | {"keys", "client-api"}
# What each part may include besides itself.
RULES = {
    "common": set(),
    # Prometheus metrics and JSON log lines for any program.
    "metrics": {"common"},
    "proto": {"common"},
    "keys": {"common"},
    # The public headers expose nothing internal: no transport, no key files.
    "client-api": BASE,
    "client-lib": CLIENT | {"client-embedding"},
    "client-embedding": BASE | {"client-api"},
    "client-flags": BASE | {"client-api"},
    # Python's compiled part reads the wire alone: it links no C++ client.
    "client-python": BASE,
    "client-view": CLIENT | {"client-flags", "metrics"},
    "client-conformance": CLIENT | {"client-flags"},
    "world": {"common"},
    "server": BASE | {"keys", "world", "metrics"},
    "embedded": CLIENT | {"client-embedding", "server", "world"},
    # pong-web is one more client of the servers, as pong-view is (its log lines: metrics').
    "web": CLIENT | {"client-flags", "metrics"},
    # Recorded episodes as Minari-layout HDF5 files, and the tools that record and replay them.
    "dataset": CLIENT | {"client-flags", "metrics"},
    # The agent's own layers are held apart by check_agent_isolation.sh.
    "agent": CLIENT | {"client-flags", "embedded", "dataset", "metrics"},
    "bench": CLIENT | {"client-lib", "client-embedding", "client-flags", "client-conformance",
                       "server", "world", "embedded"},
    "tests": None,  # tests may include anything
}

INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')


def part_of(path, table):
    for prefix, part in table:
        if path.startswith(prefix):
            return part
    return None


def main():
    root = pathlib.Path(sys.argv[1])
    offences = 0
    files = 0
    for source in sorted(root.rglob("*")):
        if source.suffix not in (".h", ".cc") or not source.is_file():
            continue
        relative = source.relative_to(root).as_posix()
        if relative.startswith(("build", ".")) or "/corpus/" in relative:
            continue
        part = part_of(relative, PARTS_BY_FOLDER)
        if part is None:
            print(f"{relative}: in no part of the layout; add its folder to {sys.argv[0]}")
            offences += 1
            continue
        allowed = RULES[part]
        files += 1
        if allowed is None:
            continue
        for number, line in enumerate(source.read_text().splitlines(), 1):
            match = INCLUDE.match(line)
            if not match:
                continue
            target = part_of(match.group(1), PARTS_BY_INCLUDE)
            if target is None:
                print(f"{relative}:{number}: includes \"{match.group(1)}\", in no part")
                offences += 1
            elif target != part and target not in allowed:
                may = ", ".join(sorted(allowed)) or "nothing"
                print(f"{relative}:{number}: {part} includes {target} (\"{match.group(1)}\"); "
                      f"{part} may include only {may}")
                offences += 1
    print(f"{files} files, {offences} includes against the layout")
    return 1 if offences else 0


if __name__ == "__main__":
    sys.exit(main())
