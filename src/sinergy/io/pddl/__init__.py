"""The PDDL front end: the reader (:mod:`.parser`: by hand, :mod:`.fast`, or on the ``pddl``
package's Lark grammar, :mod:`.grammar`) and the checks and rewrites of action schemas as read
(:mod:`.check`)."""

from .parser import (
    SUPPORTED_REQUIREMENTS,
    build_domain,
    check_depth,
    domain_for,
    is_pddl_file,
    parse_domain_text,
    parse_problem_text,
    read_domain,
    read_problem,
)

__all__ = [
    "SUPPORTED_REQUIREMENTS",
    "build_domain",
    "check_depth",
    "domain_for",
    "is_pddl_file",
    "parse_domain_text",
    "parse_problem_text",
    "read_domain",
    "read_problem",
]
