#!/usr/bin/env python3
"""clang-tidy over every C++ source of a build's compilation database, in units (scripts/lint.sh).

A source checked alone makes clang-tidy parse and match the standard library, GoogleTest,
Boost and the generated protobuf headers once per source: that is most of its time, and none
of their findings is shown. So the sources are checked in units: a unit is one generated file
of the build folder (BUILD/lint/NAME/unit.cc, beside its compile_commands.json) that includes
up to UNIT_SIZE sources of one top-level part of the tree, compiled with the union of their
include folders and definitions (warning flags dropped: compiler warnings are the compilers'
gate). clang-tidy reports what it finds in each source and in our headers (the header filter
covers every top-level folder of the tree but build folders), each finding once.

A unit whose sources do not compile as one (two of them defining the same name in an
anonymous namespace) is split, and none of its findings is kept: a compile error makes
clang-tidy drop findings of the sources that compiled as well. When the errors are all in some
of its sources, the others are checked again as a unit without them and those apart; otherwise
both halves are checked again. The tree's sources compile as units; a split costs a run. A single source is checked with the build's own command.
Sources whose flags cannot be merged (the Python extension's, which includes our tree as
system headers) are checked alone. Every source is checked either way. A unity build's
database names CMake's generated batches (BUILD/.../Unity/unity_N_cxx.cxx): the sources each
includes are checked, with its flags.
"""

import argparse
import collections
import concurrent.futures
import copy
import json
import os
import re
import resource
import shlex
import subprocess
import sys
import threading
import time

FINDING = re.compile(r"^(/[^:\s]+):(\d+):(\d+): (warning|error): (.*) \[([a-z0-9.,-]+)\]$")
COMPILE_ERROR = "[clang-diagnostic-error]"


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--src", required=True, help="the source tree (holds .clang-tidy)")
    parser.add_argument("--build", required=True, help="the build folder")
    parser.add_argument("--files", default="", help="regex over sources' paths from the tree")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--unit-size", type=int, default=32)
    parser.add_argument("--clang-tidy", default="clang-tidy-14")
    parser.add_argument("--log", required=True, help="the whole output goes here")
    return parser.parse_args()


class Source:
    """One compile command: its file and the flags a unit can merge or must keep."""

    def __init__(self, entry):
        directory = entry["directory"]
        self.file = os.path.normpath(os.path.join(directory, entry["file"]))
        args = entry["arguments"] if "arguments" in entry else shlex.split(entry["command"])
        self.compiler = args[0]
        # Whether the database names a unity batch that includes the file, not the file.
        self.in_unity = False
        self.includes, self.system_includes, self.defines, self.other = [], [], [], []
        i = 1
        while i < len(args):
            arg = args[i]
            if arg in ("-o", "-MF", "-MT", "-MQ", "-I", "-isystem", "-D") and i + 1 < len(args):
                arg, i = (arg + args[i + 1] if arg in ("-I", "-isystem", "-D") else None), i + 1
            i += 1
            if arg is None or arg in ("-c", "-MD", "-MMD") or arg.startswith("-W"):
                continue
            if os.path.normpath(os.path.join(directory, arg)) == self.file:
                continue
            if arg.startswith("-isystem"):
                self.system_includes.append(os.path.normpath(os.path.join(directory, arg[8:])))
            elif arg.startswith("-I"):
                self.includes.append(os.path.normpath(os.path.join(directory, arg[2:])))
            elif arg.startswith("-D"):
                self.defines.append(arg)
            else:
                self.other.append(arg)

    def merge_key(self, src, builds):
        """Sources of one key can share a unit. A source with a folder of our tree (not of a
        build's) as a system include folder sees our headers as system ones: merged, it would
        hide the others' findings there."""
        own_system = any(inside(p, src) and not any(inside(p, b) for b in builds)
                         for p in self.system_includes)
        return (self.compiler, tuple(self.other), self.file if own_system else "")


MAIN = re.compile(r"^(int main\(|BENCHMARK_MAIN\(\))", re.MULTILINE)
SMALL_PART = 4


def defines_main(source):
    with open(source.file, encoding="utf-8", errors="replace") as text:
        return MAIN.search(text.read()) is not None


def make_units(sources, src, builds, unit_size):
    """Units of at most unit_size sources of one top-level part of the tree (agent/, server/,
    tests/, ...) and one merge key, evenly sized, each with at most one main(): the parts'
    sources include much the same headers, and each unit costs a parse and a match of the
    standard library, GoogleTest, Boost and protobuf whatever its size. Parts of fewer than
    SMALL_PART sources share one group."""
    part_of = {s.file: os.path.relpath(s.file, src).split(os.sep)[0] for s in sources}
    per_part = collections.Counter(part_of.values())
    groups = collections.defaultdict(list)
    for source in sorted(sources, key=lambda s: s.file):
        part = part_of[source.file]
        if per_part[part] < SMALL_PART:
            part = ""
        groups[(source.merge_key(src, builds), part)].append(source)
    units = []
    for members in groups.values():
        mains = [m for m in members if defines_main(m)]
        count = max(-(-len(members) // unit_size), len(mains))
        group_units = [[m] for m in mains] + [[] for _ in range(count - len(mains))]
        for source in members:
            if source not in mains:
                min(group_units, key=len).append(source)
        units.extend(sorted(u, key=lambda s: s.file) for u in group_units)
    return units


class Linter:
    def __init__(self, args):
        self.args = args
        self.lock = threading.Lock()
        self.units = 0
        self.runs = 0

    def tidy(self, build_db, path, extra):
        args = self.args
        with self.lock:
            self.runs += 1
        command = [args.clang_tidy, "-p", build_db, "-quiet", "-warnings-as-errors=*",
                   "--config-file=" + os.path.join(args.src, ".clang-tidy"),
                   "-header-filter=" + args.header_filter] + extra + [path]
        done = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True, errors="replace", check=False)
        return done.returncode, done.stdout

    def new_unit(self, members):
        """Writes a unit including the members, with its compilation database; its path."""
        with self.lock:
            self.units += 1
            folder = os.path.join(self.args.build, "lint", "unit_%03d" % self.units)
        os.makedirs(folder, exist_ok=True)
        path = os.path.join(folder, "unit.cc")
        with open(path, "w", encoding="utf-8") as unit:
            unit.write("// Written by scripts/lint.sh: these sources checked as one unit.\n")
            unit.writelines('#include "%s"\n' % m.file for m in members)
        merged = {"includes": [], "system_includes": [], "defines": []}
        for source in members:
            for name, values in merged.items():
                values.extend(v for v in getattr(source, name) if v not in values)
        includes = [p for p in merged["includes"] if p not in merged["system_includes"]]
        arguments = ([members[0].compiler] + members[0].other + merged["defines"] +
                     ["-I" + p for p in includes] +
                     [a for p in merged["system_includes"] for a in ("-isystem", p)] +
                     ["-c", path])
        with open(os.path.join(folder, "compile_commands.json"), "w", encoding="utf-8") as db:
            json.dump([{"directory": folder, "file": path, "arguments": arguments}], db, indent=1)
        return folder, path

    def check(self, members):
        """Returns [(checked file, exit code, output)] and notes on units that were split."""
        if len(members) == 1 and not members[0].in_unity:
            code, out = self.tidy(self.args.build, members[0].file, [])
            return [(members[0].file, code, out)], []
        folder, path = self.new_unit(members)
        # bugprone-suspicious-include would name the unit's own #include of each source.
        code, out = self.tidy(folder, path, ["-checks=-bugprone-suspicious-include"])
        errors = [line for line in out.splitlines() if line.endswith(COMPILE_ERROR)]
        # A source of a unity batch has no command of its own in the database: alone, it is
        # checked as a unit of one, whose errors are its own.
        if not errors or len(members) == 1:
            return [(path, code, out)], []
        # A unit with a compile error reports less than its sources hold: clang-tidy drops
        # findings of the sources that compiled too. So no finding of it is kept: when the
        # errors are all in some of the sources (the later definition of a name), the others
        # are checked again as a unit without them and those apart; otherwise each half again.
        at_fault = [m for m in members if any(e.startswith(m.file + ":") for e in errors)]
        results = []
        if at_fault and len(at_fault) < len(members) and all(
                any(e.startswith(m.file + ":") for m in at_fault) for e in errors):
            again = [[m for m in members if m not in at_fault], at_fault]
        else:
            again = [members[:len(members) // 2], members[len(members) // 2:]]

        def names(group):
            return ", ".join(os.path.relpath(m.file, self.args.src) for m in group)

        notes = ["%s does not compile as one (%s): checked again: %s"
                 % (os.path.relpath(path, self.args.src), errors[0],
                    "; ".join("(%s)" % names(group) for group in again))]
        for group in again:
            group_results, group_notes = self.check(group)
            results += group_results
            notes += group_notes
        return results, notes


UNITY_FILE = re.compile(r"/CMakeFiles/[^/]+\.dir/Unity/unity_\d+_cxx\.cxx$")
UNITY_INCLUDE = re.compile(r'^#include "(/[^"]+)"$', re.MULTILINE)


def unity_members(source):
    """The sources a unity build's generated file (CMAKE_UNITY_BUILD) includes, each with that
    file's flags; any other source as it is."""
    if not UNITY_FILE.search(source.file):
        return [source]
    with open(source.file, encoding="utf-8") as text:
        included = UNITY_INCLUDE.findall(text.read())
    members = []
    for path in included:
        member = copy.copy(source)
        member.file = os.path.normpath(path)
        member.in_unity = True
        members.append(member)
    return members


def inside(path, folder):
    return path == folder or path.startswith(folder + "/")


def build_folders(src, build):
    """The build folder and every top-level folder of the tree that is one."""
    folders = [os.path.join(src, name) for name in os.listdir(src)
               if os.path.exists(os.path.join(src, name, "CMakeCache.txt"))]
    return [build] + folders


def header_filter(src, build):
    """Every top-level folder of the tree but hidden ones and build folders."""
    builds = build_folders(src, build)
    folders = [re.escape(name) for name in sorted(os.listdir(src))
               if not name.startswith(".") and os.path.isdir(os.path.join(src, name)) and
               os.path.join(src, name) not in builds]
    return "^" + re.escape(src) + "/(" + "|".join(folders) + ")/"


def main():
    args = parse_args()
    args.src = os.path.realpath(args.src)
    args.build = os.path.realpath(args.build)
    args.header_filter = header_filter(args.src, args.build)
    with open(os.path.join(args.build, "compile_commands.json"), encoding="utf-8") as db:
        entries = json.load(db)
    pattern = re.compile(args.files)
    sources, seen = [], set()
    for source in (s for entry in entries for s in unity_members(Source(entry))):
        relative = os.path.relpath(source.file, args.src)
        generated = source.file.startswith(args.build + "/") or relative.startswith("..")
        if generated or source.file in seen or not pattern.search(relative):
            continue
        seen.add(source.file)
        sources.append(source)
    if not sources:
        print("no source of %s matches %r" % (args.build, args.files))
        return 1
    units = make_units(sources, args.src, build_folders(args.src, args.build), args.unit_size)
    lint_dir = os.path.join(args.build, "lint")
    if os.path.isdir(lint_dir):
        subprocess.run(["rm", "-rf", lint_dir], check=True)

    linter = Linter(args)
    start, load_start = time.monotonic(), os.getloadavg()[0]
    print("clang-tidy over %d sources of %s in %d units, %d at a time (load %.1f)"
          % (len(sources), os.path.relpath(args.build, args.src), len(units), args.jobs,
             load_start), flush=True)
    findings, failures = {}, []
    with open(args.log, "w", encoding="utf-8") as log, \
            concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        # The largest units first, so that the last to finish is a small one.
        jobs = [pool.submit(linter.check, unit) for unit in sorted(units, key=lambda u: -len(u))]
        for job in concurrent.futures.as_completed(jobs):
            results, notes = job.result()
            for note in notes:
                print(note, flush=True)
            for path, code, out in results:
                log.write("==== %s (exit %d)\n%s" % (path, code, out))
                log.flush()
                lines = out.splitlines()
                found = 0
                for n, line in enumerate(lines):
                    match = FINDING.match(line)
                    if not match:
                        continue
                    found += 1
                    key = match.group(1, 2, 3, 5)
                    if key not in findings:
                        findings[key] = "\n".join(lines[n:n + 3])
                        print(findings[key], flush=True)
                if code != 0 and found == 0:
                    failures.append(path)
                    print("clang-tidy failed on %s (exit %d) without a finding:\n%s"
                          % (path, code, "\n".join(lines[-20:])), flush=True)
    elapsed = time.monotonic() - start
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    print("clang-tidy: %d finding(s) in %d sources (%d runs), %dm%02ds wall, %.0f CPU-s, "
          "%d jobs, load %.1f at the start and %.1f at the end"
          % (len(findings), len(sources), linter.runs, elapsed // 60, elapsed % 60,
             usage.ru_utime + usage.ru_stime, args.jobs, load_start, os.getloadavg()[0]))
    if findings or failures:
        print("each finding names its check: fix the code (a NOLINT(check) needs a comment that "
              "says why); the whole output is %s" % os.path.relpath(args.log, args.src))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
