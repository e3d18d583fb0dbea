"""FMI (Functional Mock-up Interface) export of compiled models: :func:`export_fmu`.

FMI 2.0 Model Exchange and Co-Simulation FMUs of continuous models (see ``docs/fmi.md``);
FMI 3.0 and the import of FMUs as components are not implemented yet. FMPy (the ``fmi``
extra) provides the standard FMI headers the build compiles against.
"""

from acausal.fmi.export import export_fmu

__all__ = ["export_fmu"]
