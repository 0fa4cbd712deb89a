"""What pyproject.toml cannot declare stably: the compiled root scan of ``augerviz.models.roots``
and
the trained networks shipped beside the package in a wheel (``share/augerviz/assets``, where
:func:`augerviz.diagnostics.networks.default_assets_dir` finds them outside a source checkout),
and the bundled recording library (``share/augerviz/recordings``, where
:func:`augerviz.recording.library.default_recordings_dir` finds it).
"""

from pathlib import Path

from setuptools import Extension, setup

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
        )
    ],
    data_files=[
        ("share/augerviz/assets", NETWORKS),
        ("share/augerviz/recordings", RECORDINGS),
    ],
)
