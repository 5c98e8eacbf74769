"""Build the optional compiled accelerator: the modules of ``cohortsim.core.accel.ACCELERATED``
compiled in place with mypyc, and the stamp that lets ``import cohortsim`` use them.

    python tools/build_accel.py           # build (about 2 minutes on 2 cores), or say why not
    python tools/build_accel.py --clean   # remove the build: cohortsim runs from source

Without a C compiler or mypy it builds nothing, says so in one line and exits 0: cohortsim then
runs as pure Python, with the same results. The source stays the truth: an edited module makes
``import cohortsim`` ignore the whole build until this runs again.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ["COHORTSIM_PURE"] = "1"  # never import a stale build while building a new one

from cohortsim.core import accel  # noqa: E402


def built_files() -> list[Path]:
    """Every file a build leaves in the package (compiled modules, the shared library, stamp)."""
    out = [accel.STAMP]
    for m in accel.ACCELERATED:
        stem = accel.source_path(m).with_suffix("")
        out += stem.parent.glob(stem.name + ".*.so")
    out += accel.PACKAGE.glob(accel.GROUP.rsplit(".", 1)[1] + "__mypyc*.so")
    return [p for p in out if p.exists()]


def clean() -> int:
    for p in built_files():
        p.unlink()
    return len(built_files())


def compiler() -> str | None:
    """The C compiler Python's build would call, if it is installed."""
    cc = (sysconfig.get_config_var("CC") or "cc").split()[0]
    return shutil.which(cc)


def build() -> int:
    if compiler() is None:
        print("build_accel: no C compiler found; cohortsim runs as pure Python (the same results)")
        return 0
    try:
        import mypy.version
        from mypyc.build import mypycify  # noqa: F401  (checked here, used in the child)
    except ImportError:
        print("build_accel: mypy is not installed (the 'accel' extra); cohortsim runs as pure Python")
        return 0
    clean()
    sources = [str(accel.source_path(m).relative_to(ROOT)) for m in accel.ACCELERATED]
    digest = accel.digest()  # what is compiled: a source edited during the build will not match
    with tempfile.TemporaryDirectory(prefix="cohortsim-accel-") as tmp:
        script = (
            "from setuptools import setup\nfrom mypyc.build import mypycify\n"
            "setup(name='cohortsim-accel', packages=[], py_modules=[],\n"
            f"      ext_modules=mypycify(['--ignore-missing-imports', '--follow-imports=silent', *{sources!r}],\n"
            f"                           opt_level='3', group_name={accel.GROUP!r}, target_dir={tmp!r}))\n")
        setup = Path(tmp) / "setup_accel.py"
        setup.write_text(script)
        print(f"build_accel: compiling {len(sources)} modules with mypyc {mypy.version.__version__} "
              "(about 2 minutes)", flush=True)
        # From the checkout root: mypyc names the modules by their paths, and --inplace puts
        # each compiled module beside its source. No fused multiply-add: a*b + c must round
        # twice, as Python's floats do, or a CPU with FMA (every aarch64, an x86 built for it)
        # would move the results in their last digits.
        env = {**os.environ, "CFLAGS": f"{os.environ.get('CFLAGS', '')} -ffp-contract=off".strip()}
        done = subprocess.run([sys.executable, str(setup), "-q", "build_ext", "--inplace",
                               "--build-temp", str(Path(tmp) / "temp")], cwd=ROOT, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if done.returncode != 0:
        clean()
        tail = "\n".join(done.stdout.splitlines()[-15:])
        print(f"{tail}\nbuild_accel: the build failed (above); cohortsim runs as pure Python", file=sys.stderr)
        return 1
    stamp = {"python": accel.python_tag(), "mypy": mypy.version.__version__, "sources": digest}
    accel.STAMP.write_text(json.dumps(stamp, indent=1) + "\n")
    missing = [m for m in accel.ACCELERATED if not accel._compiled(m)]
    if missing:
        clean()
        print(f"build_accel: {missing[0]} was not compiled; cohortsim runs as pure Python", file=sys.stderr)
        return 1
    print(f"build_accel: built {len(sources)} compiled modules; `import cohortsim` uses them "
          f"(COHORTSIM_PURE=1 runs the source)")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clean", action="store_true", help="remove the build and run from source")
    args = ap.parse_args()
    if args.clean:
        left = clean()
        print("build_accel: removed the compiled build" if not left else f"build_accel: {left} files left")
        return 0
    return build()


if __name__ == "__main__":
    sys.exit(main())
