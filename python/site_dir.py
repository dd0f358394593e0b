"""Prints where a prefix's modules go for this interpreter, relative to the prefix.

The platlib of the interpreter's default install scheme, taken relative to the prefix that scheme
installs into: Debian's `posix_local` installs into <sys.prefix>/local (lib/python3.X/dist-packages,
on sys.path for /usr/local), other builds' `posix_prefix` into sys.prefix
(lib/python3.X/site-packages). python/CMakeLists.txt's HYPERFIT_PYTHON_INSTALL_DIR defaults to it;
`--on-path` checks that the interpreter imports from that directory under its own install prefix.
"""
import os
import sys
import sysconfig

# a stand-in root: the scheme's paths below it are the relative ones
ROOT = "/prefix"


def scheme():
    """The interpreter's default install scheme (posix_prefix before Python 3.10)."""
    get = getattr(sysconfig, "get_default_scheme", None)
    return get() if get else "posix_prefix"


def install_prefix():
    """The prefix scheme() installs into (Debian: /usr/local for /usr/bin/python3)."""
    local = os.path.join(sys.prefix, "local")
    return local if scheme() == "posix_local" else sys.prefix


def site_dir():
    """The platlib of scheme() relative to the prefix it installs into."""
    name = scheme()
    path = os.path.relpath(sysconfig.get_path("platlib", name, vars={"base": ROOT, "platbase": ROOT}), ROOT)
    # posix_local's prefix is <sys.prefix>/local: the part below that is the one under a prefix
    if name == "posix_local" and path.startswith("local" + os.sep):
        path = path[len("local" + os.sep):]
    return path


def main(argv):
    """Prints site_dir(); with --on-path, exits 1 unless install_prefix()/site_dir() is on sys.path."""
    if argv == ["--on-path"]:
        path = os.path.join(install_prefix(), site_dir())
        print(path)
        return 0 if path in sys.path else 1
    print(site_dir())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
