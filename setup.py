"""The compiled part of augerviz: the per-beam root scan of ``augerviz.roots``.

Everything else is configured in pyproject.toml; setuptools' stable way to declare a C
extension is still this file.
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("augerviz._roots", sources=["src/augerviz/_roots.c"])])
