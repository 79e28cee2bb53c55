"""The built-in example domains: briefcase (the paper's Fig. 2), robot and two-robots (RNP,
2RNP, on the shared grid of :mod:`.grid`) and brnp (hierarchical). They load by name through
:func:`sinergy.io.domains.load_domain`."""
