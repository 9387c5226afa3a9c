"""The application layer: the ``cuik`` command, model files, reports, JSON, exit codes, plots.

Imports the core and the kinematic layer, never a front end: front ends register
their model kinds and commands in :mod:`cuik.app.registry`::

    cli             the command and its built-in subcommands
    arguments       flags and argument types shared by every subcommand
    registry        model kinds and commands, filled by front ends (entry points)
    models          the Model record, TOML reading, field checks
    loading         load_model: a file to a Model, by its kind
    equations_model the built-in ``equations`` kind
    minibex         IBEX's Minibex files (``.bch``), the subset cuik reads
    report          text tables of results
    fixed           the fixed variables of a model, put back into its results
    jsonio          the JSON documents
    deadline        --timeout while a model is read and compiled (an alarm)
    interrupts      where a Ctrl-C is delivered (deferred in llvmlite, never lost)
    advice          the warning before a solve that would not end
    exit_codes      the exit status table
    progress        the progress line
    plotting        matplotlib, picture paths, the drawing of solution boxes
"""
