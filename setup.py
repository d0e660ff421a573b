"""`pip install .` from a checkout, offline: CMake builds the module from Debian's packages.

scikit-build-core is not in Debian 12, so this small setup.py drives CMake itself: it
configures build/pip (ccache used when on PATH) for the interpreter running pip, builds
the one target obscura_python, and installs the resulting obscura*.so. No network is
needed (no build isolation is involved: there is no pyproject.toml). Debian's Python is
externally managed, so install into a virtual environment that sees Debian's NumPy:

    /usr/bin/python3 -m venv --system-site-packages ~/obscura-env
    ~/obscura-env/bin/pip install .

Set OBSCURA_CMAKE_BUILD_DIR to build elsewhere and OBSCURA_BUILD_JOBS for parallelism.
"""

import os
import pathlib
import re
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent


def project_version():
    match = re.search(r"project\(obscura VERSION ([0-9.]+)", (ROOT / "CMakeLists.txt").read_text())
    return match.group(1)


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build_dir = pathlib.Path(os.environ.get("OBSCURA_CMAKE_BUILD_DIR", ROOT / "build" / "pip"))
        configure = ["cmake", "-S", str(ROOT), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release",
                     f"-DPython3_EXECUTABLE={sys.executable}", "-DOBSCURA_PYTHON=ON", "-DOBSCURA_BUILD_TESTS=OFF",
                     "-DOBSCURA_BUILD_BENCHMARKS=OFF", "-DCMAKE_DISABLE_PRECOMPILE_HEADERS=ON"]
        if shutil.which("ccache"):
            configure.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        subprocess.check_call(configure)
        jobs = os.environ.get("OBSCURA_BUILD_JOBS", str(os.cpu_count() or 1))
        subprocess.check_call(["cmake", "--build", str(build_dir), "--target", "obscura_python", "-j", jobs])
        built = sorted((build_dir / "python").glob("obscura*.so"))
        if not built:
            raise RuntimeError(f"CMake built no obscura*.so in {build_dir / 'python'}")
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[0], target)


setup(
    name="obscura",
    version=project_version(),
    description="Privacy-preserving structureless visual localization (Python module)",
    python_requires=">=3.9",
    install_requires=["numpy"],
    ext_modules=[Extension("obscura", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
