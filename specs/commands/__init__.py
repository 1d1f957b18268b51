"""The command line of the specs layer: ``rolltrack check``, ``analyze`` and ``export``.

Only this package (with `sim.cli`, `sim.commands` and `protocol.commands`) knows `argparse`:
the models, their configurations and the registry are a library (`specs.registry.build`),
and the flags of each model are generated from its configuration (`specs.commands.models`).
"""
