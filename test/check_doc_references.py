#!/usr/bin/python3
"""Fails when a tracked file points its reader at something a clone of the repository does not have.

A user's clone has no project-wide notes next to it and no build machine's home directories, so every tracked text
file (`git ls-files`) is checked for:

  * a path into a `shared/` folder (`shared/docs/...`, `../shared/...`, `./shared/...`): the notes outside the
    repository. Names like `shared_ptr`, `std::shared_`, "shared library" are not paths and do not count;
  * an absolute path under a machine's own folders: /work, /home, /root, /Users, /mnt, /media, /scratch;
  * in documentation (Markdown), an absolute path under /tmp or /var/tmp: a reader's machine has nothing there
    (examples write under out/ instead). Scripts and tests may use /tmp as scratch space.
    System paths (/usr/bin/python3, /usr/share/..., /usr/include/..., /dev/null, /proc, /etc/hosts) are legitimate;
  * a Markdown page named as `docs/<name>.md`, or by its bare name (`method.md`), that the repository does not have.

Every hit is printed as file:line: what, with the line. Before the real tree the checker runs on built-in lines with
known answers, so a checker that matches nothing (or everything) fails instead of passing; this file itself, which
holds those lines, is left out of the scan.

Usage: check_doc_references.py [--source-dir DIR]
Exit status: 0 no hit, 1 hits (or the self-check failed), 2 usage.
"""
import argparse
import os
import re
import subprocess
import sys

# A path starts at the beginning of a token: the start of the line, blanks, quotes, brackets, '=' or ','.
TOKEN_START = r"(?:(?<=^)|(?<=[\s`'\"(\[<=,]))"

SHARED = re.compile(TOKEN_START + r"(?:\.{1,2}/)*shared/")
MACHINE = re.compile(TOKEN_START + r"(?:~?/)(?:work|home|root|Users|mnt|media|scratch)(?=/|\b)")
SCRATCH = re.compile(TOKEN_START + r"/(?:var/)?tmp(?=/|\b)")
DOCS_PAGE = re.compile(TOKEN_START + r"(docs/[A-Za-z0-9_.-]+\.md)\b")
BARE_PAGE = re.compile(TOKEN_START + r"([A-Za-z0-9_-]+\.md)\b")

# Files the package writes when it runs, which a reader finds after running it, not in the repository.
WRITTEN_PAGES = {"report.md"}

# (line, is Markdown, the findings expected) for the self-check.
SELF_CHECK = [
    ("see `shared/docs/method.md` §6", True, ["shared"]),
    ("(shared/docs/ros-on-debian.md, pitfall 1)", False, ["shared"]),
    ("cp ../shared/docs/x .", False, ["shared"]),
    ("less ./shared/docs/method.md", True, ["shared"]),
    ("Wire format: `/work/shared/docs/ardrone2-protocol.md`.", True, ["machine"]),
    ("log in /home/user/.ros/log", False, ["machine"]),
    ("cd /root/ardrone_nav", False, ["machine"]),
    ("--decode /tmp/frames", True, ["scratch"]),
    ("the model of docs/nowhere.md §6", True, ["page"]),
    ("as tracker-design.md says", True, ["page"]),
    ("boost::shared_ptr<const Navdata> and std::shared_ptr", False, []),
    ("std::shared_mutex, a shared library, shared memory", False, []),
    ("#!/usr/bin/python3", False, []),
    ("headers in /usr/include/<pkg>, data in /usr/share/sweethome3d/", True, []),
    ("> /dev/null 2>&1; cat /proc/cpuinfo; /etc/hosts", True, []),
    ("${PROJECT_SOURCE_DIR}/srv/*.srv and $ROS_HOME/log", False, []),
    ("logs pile up in `~/.ros/log` otherwise", True, []),
    ("tee /tmp/ardrone_nav_ci_test.log", False, []),
    ("docs/method.md §5 and method.md §6, out/mission/report.md", True, []),
    ("https://github.com/tum-vision/tum_ardrone/blob/master/README.md", True, []),
    ("rosparam get /ardrone_sim/trajectory_file", True, []),
]


def findings(line, markdown, pages):
    """The kinds of problem on one line: 'shared', 'machine', 'scratch', 'page', each with its text."""
    out = []
    for m in SHARED.finditer(line):
        out.append(("shared", "a path into the shared notes outside the repository", m.group(0)))
    for m in MACHINE.finditer(line):
        out.append(("machine", "an absolute path on a particular machine", m.group(0)))
    if markdown:
        for m in SCRATCH.finditer(line):
            out.append(("scratch", "a /tmp path in documentation (a reader's machine has nothing there)", m.group(0)))
    for m in DOCS_PAGE.finditer(line):
        if m.group(1) not in pages:
            out.append(("page", "a page the repository does not have", m.group(1)))
    for m in BARE_PAGE.finditer(line):
        name = m.group(1)
        if name not in WRITTEN_PAGES and "docs/" + name not in pages and name not in pages:
            out.append(("page", "a page the repository does not have", name))
    return out


def self_check():
    pages = {"docs/method.md", "README.md"}
    ok = True
    for line, markdown, expected in SELF_CHECK:
        got = sorted(kind for kind, _, _ in findings(line, markdown, pages))
        if got != sorted(expected):
            print("self-check: %r gave %s, expected %s" % (line, got or "nothing", expected or "nothing"))
            ok = False
    return ok


def tracked_files(root):
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "-z"], check=True, capture_output=True).stdout
        return [p for p in out.decode("utf-8", "surrogateescape").split("\0") if p]
    except (OSError, subprocess.CalledProcessError):
        # Not a git checkout (an exported tree): every file but the build and output folders.
        files = []
        for d, dirs, names in os.walk(root):
            dirs[:] = [x for x in dirs if not x.startswith(".") and x not in ("out", "__pycache__")]
            files += [os.path.relpath(os.path.join(d, n), root) for n in names]
        return files


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source-dir", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    args = parser.parse_args()
    root = os.path.abspath(args.source_dir)

    if not self_check():
        print("check_doc_references: the self-check failed; the checker itself is wrong")
        return 1

    files = tracked_files(root)
    pages = {f for f in files if f.endswith(".md")}
    hits = 0
    checked = 0
    me = os.path.realpath(__file__)
    for rel in sorted(files):
        path = os.path.join(root, rel)
        if os.path.realpath(path) == me:
            continue  # its patterns and self-check lines are what it looks for; the self-check covers it
        try:
            with open(path, "rb") as f:
                data = f.read()
        except OSError:
            continue  # listed but gone (deleted in the working tree)
        if b"\0" in data:
            continue  # binary (images)
        checked += 1
        markdown = rel.endswith(".md")
        text = data.decode("utf-8", "replace")
        for number, line in enumerate(text.splitlines(), 1):
            for _, what, found in findings(line, markdown, pages):
                print("%s:%d: %s: %s\n    %s" % (rel, number, what, found, line.strip()))
                hits += 1
    if hits:
        print("check_doc_references: %d reference(s) a clone cannot follow, in %d files checked" % (hits, checked))
        print("(the project's documentation is in docs/; cite original sources, not notes outside the repository)")
        return 1
    print("check_doc_references: %d tracked files, no reference outside the repository" % checked)
    return 0


if __name__ == "__main__":
    sys.exit(main())
