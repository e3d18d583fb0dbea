"""FMI (Functional Mock-up Interface): export of compiled models (:func:`export_fmu`) and
import of FMUs as components (:func:`fmu_component`).

FMI 2.0 Model Exchange and Co-Simulation FMUs of continuous and hybrid models are exported (see
``docs/fmi.md``); FMI 2.0 Model Exchange FMUs are imported as causal blocks whose inputs and
outputs are ``RealInput``/``RealOutput`` connectors. FMI 3.0 Model Exchange FMUs are exported
too (``fmi_version="3.0"``); FMI 3.0 Co-Simulation and import are not implemented yet. FMPy
(the ``fmi`` extra) provides the standard FMI headers the build compiles against, and reads
and loads the FMUs the import calls.
"""

from acausal.fmi.export import export_fmu
from acausal.fmi.import_ import FMUBlockInfo, FMUFunction, fmu_component

__all__ = ["export_fmu", "fmu_component", "FMUBlockInfo", "FMUFunction"]
