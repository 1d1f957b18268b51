"""The properties and models of each protocol, written once and used by every runner.

The checker (``rolltrack check``), the analyses (``rolltrack analyze``, ``rolltrack export``),
the tests and the simulator's scenarios read the same property sets from here: `specs.loop`
(loop detection), `specs.ringsize` and `specs.election` (Itai-Rodeh), `specs.recovery`,
`specs.controller` (modes and the module program), `specs.world` (the loop's pose, falls and
commands as environment actions). The exact numbers behind `docs/findings.md` come from the
``*_analysis`` modules; their models can be exported for PRISM and Storm (`specs.export`).
Each study of ``analyze`` and ``export`` has a typed configuration (`specs.analysis_config`,
`specs.export_config`) and runs from Python with it (`specs.analyses.analyse`,
`specs.export.study_of`).
"""
