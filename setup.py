"""Package list for setuptools; everything else is in pyproject.toml.

The data files live in the top-level ``resources/`` folder of the source tree
and are installed as the package ``app.resources`` (found at run time with
importlib.resources, see app/paths.py).  A pyproject ``packages.find`` table
cannot add a package from another folder, hence this file.
"""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["app", "app.*"]) + ["app.resources"],
    package_dir={"app.resources": "resources"},
)
