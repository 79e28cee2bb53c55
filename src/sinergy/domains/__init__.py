"""The built-in example domains: briefcase (the paper's Fig. 2), robot and two-robots (RNP,
2RNP, on the shared grid of :mod:`.grid`), brnp (hierarchical) and blocks (the README's
"Writing a domain" example, a Python domain written as a user would). They load by name through
:func:`sinergy.io.domains.load_domain`."""
