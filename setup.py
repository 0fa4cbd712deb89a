"""What pyproject.toml cannot declare stably: the compiled root scan of ``augerviz.models.roots``
(optional: without a C compiler, or if it fails to build, the install goes on and the root scan
runs its NumPy fallback, :mod:`augerviz.models.numpy_scan`; ``augerviz --version`` says which)
and
the trained networks shipped beside the package in a wheel (``share/augerviz/assets``, where
:func:`augerviz.diagnostics.networks.default_assets_dir` finds them outside a source checkout),
and the bundled recording library (``share/augerviz/recordings``, where
:func:`augerviz.recording.library.default_recordings_dir` finds it).
"""

import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext


class OptionalBuildExt(build_ext):
    """Build the extension if a compiler can; otherwise say so and install without it.

    ``Extension(optional=True)`` covers a failed compilation, but not a compiler that is
    missing when the build starts (distutils raises a platform error before compiling), so
    both are caught here."""

    def run(self) -> None:
        try:
            super().run()
        except Exception as exc:  # CCompilerError, PlatformError, OSError: no usable compiler
            self._skip(exc)

    def build_extension(self, ext: Extension) -> None:
        try:
            super().build_extension(ext)
        except Exception as exc:
            self._skip(exc)

    @staticmethod
    def _skip(exc: Exception) -> None:
        print(
            f"warning: the C root scan was not built ({exc}); augerviz uses its NumPy "
            "fallback (same results, slower)",
            file=sys.stderr,
        )

NETWORKS = ["assets/networks.npz", "assets/networks_manifest.json"]
RECORDINGS = sorted(str(p) for p in Path("recordings").glob("*.h5"))

setup(
    ext_modules=[
        Extension(
            "augerviz.models._roots",
            sources=[
                "src/augerviz/models/_roots.c",
                "src/augerviz/models/_roots_det.c",
                "src/augerviz/models/_roots_count.c",
            ],
            depends=["src/augerviz/models/_roots.h"],
            optional=True,
        )
    ],
    cmdclass={"build_ext": OptionalBuildExt},
    data_files=[
        ("share/augerviz/assets", NETWORKS),
        ("share/augerviz/recordings", RECORDINGS),
    ],
)
