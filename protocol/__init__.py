"""The paper's protocols as pure message-passing automata, and the machinery that runs them.

Nothing here imports pybullet, numpy or ``specs``: the checker, the simulator and the tests
all run these same objects (`docs/api.md` shows how to write and check a new one).

========================  ==============================================================
``automaton``             `Automaton`, events (`Start`, `Receive`, `Tick`, `Sense`...),
                          effects (`Send`, `Actuate`, `Note`), `Stack` of layers
``topology``              modules, ports and links; `Topology` and its text form
``network``               channels: order, capacity, loss, duplication, deadlines
``system``                `System`: one automaton on every module of a topology (the model)
``wiring``                a `System`'s channels, routes and state layout (`Wiring`, `Layout`)
``ac``                    AC probes and connection types
``hormone``               NOTALOOP hormone loop detection (Table 2)
``ringsize``              Itai-Rodeh ring size
``election``              Itai-Rodeh leader election
``recovery``              hop-counted recovery (section 4, Table 3 as data)
``modes``                 mode switching (Pseudocode 1)
``controller``            the module program: every layer in one `Stack`
``checker``               BFS, liveness, symmetry, Markov analysis, traces, export, Storm
========================  ==============================================================
"""
