"""C code generation for the hand (``forcedist codegen``).

The exported solvers (:mod:`forcedist.exported`, the layer below this one) are CasADi SX/MX
functions, the same ones the Python solvers evaluate; :mod:`.package` writes them with CasADi's
code generator next to a small C driver rendered from ``templates/`` (input check, iteration
loop with the fixed cap, fallback, safe output) and its manifest (:mod:`.manifest`, what it
was made from), :mod:`.build` compiles and caches the package (keyed on the manifest) and loads
it with ctypes (the registered ``c:<name>`` solvers), :mod:`.timing` runs the C
timing program (:func:`c_timing`)."""

from forcedist.codegen.build import CompiledLibrary, compiled_package
from forcedist.codegen.package import Package, generate
from forcedist.codegen.timing import c_timing
from forcedist.exported import EXPORTS, exported

__all__ = [
    "EXPORTS",
    "CompiledLibrary",
    "Package",
    "c_timing",
    "compiled_package",
    "exported",
    "generate",
]
