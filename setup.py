"""Build hook: a wheel carries copies of the top-level ``assets/`` (MJCF), the shipped
reference ``data/reference/`` and each shipped policy's numpy bundle, ``run.json`` and
``log.csv`` (``data/policies/<name>``) inside the package (``husls_lib/_bundled``), so an
installed package builds the robot and its environment and runs the study (``python -m
husls_lib.reproduce``, numpy + MuJoCo policies) without the checkout. Metadata: pyproject.toml."""
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
BUNDLE = {"assets": HERE / "assets", "reference": HERE / "data" / "reference"}


class BuildWithAssets(build_py):
    def run(self):
        super().run()
        target = Path(self.build_lib) / "husls_lib" / "_bundled"
        for name, src in BUNDLE.items():
            shutil.copytree(src, target / name, dirs_exist_ok=True,
                            ignore=shutil.ignore_patterns("README.md"))
        for policy in sorted((HERE / "data" / "policies").glob("*/bundle")):
            dest = target / "policies" / policy.parent.name
            shutil.copytree(policy, dest / "bundle", dirs_exist_ok=True)
            for f in ("run.json", "log.csv"):
                shutil.copy(policy.parent / f, dest / f)


setup(cmdclass={"build_py": BuildWithAssets})
