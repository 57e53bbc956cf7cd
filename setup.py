"""The one build step of the porescale distribution that pyproject.toml cannot declare.

Everything else (metadata, dependencies, extras, entry points) is in pyproject.toml.

The example configs live in the repository's top-level ``configs/`` folder: the docs, the tests
and users' commands name ``configs/...``.  They ship inside the package as
``porescale/example_configs/``, a data-only package that setuptools maps onto ``configs/``
(``package_dir``), so that

* a wheel built from the checkout (``pip install .``, ``pip wheel .``) or from the sdist
  (``python -m build``) holds every file of ``configs/`` under ``porescale/example_configs/``;
* the sdist holds ``configs/`` itself (package data is part of the sdist);
* nothing is copied or linked in the source tree (an editable install reads ``configs/`` of the
  checkout directly: :func:`porescale.config.examples_dir`).

The package's own data files (``PACKAGE_DATA``: the shipped pillar layouts of
``porescale/micromodel/data/``) are listed here too.

``tests/test_wheel.py`` builds the sdist, the wheel from it, installs the wheel into a fresh
virtual environment and runs the README's commands there.
"""

from setuptools import find_namespace_packages, find_packages, setup

#: the file types under configs/ that ship (run configs, matrices, case indexes and the data
#: files a config may name)
CONFIG_FILES = ["*.yaml", "*.yml", "*.json", "*.csv", "*.txt", "*.md", "*.png"]

#: porescale/example_configs and one data-only package per folder under configs/ (each listed, so
#: that setuptools distributes the folder as the package it is to Python)
#: data files inside porescale's own packages
PACKAGE_DATA = {"porescale.micromodel": ["data/*.json"]}

EXAMPLES = ["porescale.example_configs"] + [
    f"porescale.example_configs.{p}" for p in find_namespace_packages(where="configs", exclude=["*__pycache__*"])
]

setup(
    packages=find_packages(include=["porescale", "porescale.*"]) + EXAMPLES,
    package_dir={"porescale.example_configs": "configs"},
    package_data={**{p: CONFIG_FILES for p in EXAMPLES}, **PACKAGE_DATA},
)
