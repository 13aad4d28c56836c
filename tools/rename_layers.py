#!/usr/bin/python3
"""Gives each layer its own include prefix and namespace (run from anywhere;
idempotent: run it again after merging code written against the old names).

  generic DDS wrapper  transport/dds/          formation_dds/       formation::dds
  project protocol     transport/protocol/     formation_transport/ formation::transport
  node runtime         runtime/                formation_runtime/   formation::runtime

What it does, on the tracked files (README.md left alone):
  1. moves the DDS wrapper's headers to transport/dds/include/formation_dds/
     and node_runtime.{hpp,cpp} to runtime/ (when still at the old place);
  2. rewrites the includes and the paths that name them (code and docs);
  3. puts the wrapper's files in namespace formation::dds and the runtime's
     in formation::runtime;
  4. rewrites tp::X, transport::X and formation::transport::X of a wrapper or
     runtime name X to dds::X / runtime::X;
  5. in code inside namespace formation::transport or formation::runtime,
     qualifies the unqualified wrapper names (dds::X) and, outside the
     runtime, the runtime names (runtime::X);
  6. adds `namespace dds = formation::dds;` (runtime likewise) beside each
     `namespace tp = formation::transport;` of a file that needs it.
The build files (CMakeLists.txt) are edited by hand.
"""
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
DDS_HEADERS = ["config", "duration", "endpoint", "entity", "error", "listener", "participant",
               "qos_object", "reader", "topic", "waitset", "writer"]
DDS_NAMES = ["ParticipantGuid", "GuidOf", "ConfigureLoopbackIfUnset", "LoopbackConfigXml",
             "kMaxLoopbackParticipants", "DataListener", "DdsError", "Entity", "GuardCondition",
             "LapsedWriters", "Participant", "Qos", "ReadCondition", "Reader", "ReentryGuard",
             "SampleBuffer", "Topic", "WaitSet", "Writer", "ToDdsDuration", "Check", "IsAlive",
             "IsDisposed", "IsNoWriters", "kInfinite", "DeadlineFromNow", "InstanceStateName",
             "MatchedPublicationParticipants", "MatchedSubscriptionParticipants", "Duration"]
RUNTIME_NAMES = ["timing", "Interrupted", "RunWithExitCodes", "ListenerLoop", "NodeOptions",
                 "AddNodeOptions", "SetUpLogging", "ConfigureTransport", "ShutdownSignals",
                 "ScopedWatch"]
CODE = (".cpp", ".hpp", ".h", ".cc")
TEXT = CODE + (".md", ".txt", ".cmake", ".sh", ".py")


def git(*args):
    return subprocess.run(["git", "-C", str(ROOT), *args], check=True, capture_output=True,
                          text=True).stdout


def move(old, new):
    src, dst = ROOT / old, ROOT / new
    if src.exists() and not dst.exists():
        dst.parent.mkdir(parents=True, exist_ok=True)
        git("mv", old, new)


def names_re(names):
    return "(?:" + "|".join(sorted(names, key=len, reverse=True)) + ")"


DDS = names_re(DDS_NAMES)
DDS_QUALIFIED = names_re(DDS_NAMES + ["detail"])  # tp::detail:: too
RUN = names_re(RUNTIME_NAMES)


def qualify_unqualified(line, names, prefix):
    """prefix:: before each unqualified use of `names` in a code line (not
    in a comment, a string or an include)."""
    stripped = line.lstrip()
    if stripped.startswith(("//", "#", "*", "/*")):
        return line
    code, sep, comment = line.partition("//")
    parts = re.split(r'("(?:[^"\\]|\\.)*")', code)
    for i in range(0, len(parts), 2):
        parts[i] = re.sub(r"(?<![\w:.>~])(?<!TEST\()(?<!TEST_F\()(" + names + r")\b"
                          r"(?!\s*(?:=[^=]|::\s*~))",
                          prefix + r"::\1", parts[i])
    return "".join(parts) + sep + comment


def rewrite(path):
    rel = path.relative_to(ROOT).as_posix()
    text = path.read_text()
    old = text
    for h in DDS_HEADERS:
        text = text.replace(f"formation_transport/{h}.hpp", f"formation_dds/{h}.hpp")
    text = text.replace("transport/dds/include/formation_transport/",
                        "transport/dds/include/formation_dds/")
    text = text.replace("transport/protocol/include/formation_transport/node_runtime.hpp",
                        "runtime/include/formation_runtime/node_runtime.hpp")
    text = text.replace("formation_transport/node_runtime.hpp",
                        "formation_runtime/node_runtime.hpp")
    text = text.replace("transport/protocol/src/node_runtime.cpp", "runtime/src/node_runtime.cpp")
    if path.suffix == ".md":
        text = re.sub(r"\bformation::transport::(" + DDS + r")\b", r"formation::dds::\1", text)
        text = text.replace("transport::timing", "runtime::timing")
    if path.suffix in CODE:
        in_dds = rel.startswith("transport/dds/")
        in_runtime = rel.startswith("runtime/")
        if in_dds:
            text = text.replace("namespace formation::transport", "namespace formation::dds")
        if in_runtime:
            text = text.replace("namespace formation::transport", "namespace formation::runtime")
        text = text.replace("formation::transport::timing", "formation::runtime::timing")
        text = re.sub(r"\bformation::transport::(" + DDS_QUALIFIED + r")\b", r"formation::dds::\1",
                      text)
        text = re.sub(r"\bformation::transport::(" + RUN + r")\b", r"formation::runtime::\1", text)
        text = re.sub(r"(?<![\w:])(?:tp|transport)::(" + DDS_QUALIFIED + r")\b", r"dds::\1", text)
        text = re.sub(r"(?<![\w:])(?:tp|transport)::(" + RUN + r")\b", r"runtime::\1", text)
        if not in_dds and ("namespace formation::transport" in text or in_runtime):
            lines = text.split("\n")
            lines = [qualify_unqualified(l, DDS, "dds") for l in lines]
            if not in_runtime:
                lines = [qualify_unqualified(l, RUN, "runtime") for l in lines]
            text = "\n".join(lines)
        for alias, ns in (("dds", "formation::dds"), ("runtime", "formation::runtime")):
            decl = f"namespace {alias} = {ns};"
            if re.search(r"(?<![\w:])" + alias + r"::", text) and decl not in text:
                text = re.sub(r"^(\s*)namespace tp = formation::transport;$",
                              lambda m: f"{m.group(0)}\n{m.group(1)}{decl}", text, count=1,
                              flags=re.M)
        # An alias of the protocol's namespace that nothing uses any more
        # (the file may no longer include a protocol header).
        if not re.search(r"(?<![\w:])tp::", text):
            text = re.sub(r"^\s*namespace tp = formation::transport;\n", "", text, flags=re.M)
    if text != old:
        path.write_text(text)
        return True
    return False


def main():
    for h in DDS_HEADERS:
        move(f"transport/dds/include/formation_transport/{h}.hpp",
             f"transport/dds/include/formation_dds/{h}.hpp")
    move("transport/protocol/include/formation_transport/node_runtime.hpp",
         "runtime/include/formation_runtime/node_runtime.hpp")
    move("transport/protocol/src/node_runtime.cpp", "runtime/src/node_runtime.cpp")
    changed = 0
    for name in git("ls-files").split("\n"):
        if not name or name == "README.md" or name == "tools/rename_layers.py":
            continue
        path = ROOT / name
        if path.suffix in TEXT and path.is_file() and rewrite(path):
            changed += 1
    print(f"rename_layers: {changed} files rewritten", file=sys.stderr)


if __name__ == "__main__":
    main()
