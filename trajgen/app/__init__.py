"""The trajgen application: the command line and its subcommands, the demo, its report and figures, and the
paper's examples. It is the only layer that imports the library core, ``sim`` and ``drivers`` together;
nothing in the core imports it."""
