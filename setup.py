"""Build hook: a wheel carries copies of the top-level ``assets/`` (MJCF) and the shipped
reference ``data/reference/`` inside the package (``husls_lib/_bundled``), so an installed
package builds the robot and its environment without the checkout. Metadata: pyproject.toml."""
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


setup(cmdclass={"build_py": BuildWithAssets})
