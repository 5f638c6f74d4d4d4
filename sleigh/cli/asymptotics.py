"""``sleigh asymptotics LAW``: the large-speed expansion of a law, derived symbolically
(derive.asymptotics; docs/asymptotics.md). It derives, so it imports derive lazily (the
CLI's derive commands are the one place the runtime may)."""

from __future__ import annotations

import json

from sleigh.cli.options import number_option
from sleigh.core.errors import SleighError

#: exit status when the expansion does not apply to the law (one line says why)
EXIT_NOT_APPLICABLE = 1


def cmd_asymptotics(args) -> int:
    import derive
    from derive.asymptotics import NotApplicable, expand
    from derive.asymptotics.present import steps
    from derive.law.relations import parse_relations

    law = derive.load_law(args.law)
    model = derive.derive(law)
    form = args.form or ("dimensionless" if model.dimensionless is not None else "dimensional")
    system = model.form(form)
    scope = {str(p): p for p in system.parameters}
    assume = []
    for text in args.assume or []:
        try:
            rels = parse_relations(text, scope, where=f"--assume {text!r}")
        except derive.LawError as exc:
            raise SleighError(f"{exc}; the parameters of the {form} form are "
                              f"{', '.join(scope)}") from None
        for r in rels:
            if (r.lhs.free_symbols | r.rhs.free_symbols) - set(system.parameters):
                raise SleighError(f"--assume {text!r}: only the parameters of the {form} "
                                  f"form may appear ({', '.join(scope)})")
        assume += rels
    try:
        result = expand(model, form, order=args.order, assume=assume)
    except NotApplicable as exc:
        if args.json:
            print(json.dumps({"law": law.name, "form": form, "applies": False,
                              "why": str(exc)}, indent=2))
        else:
            print(f"{law.name} ({form}): does not apply: {exc}")
        return EXIT_NOT_APPLICABLE
    if args.json:
        print(json.dumps({"applies": True, **result.summary()}, indent=2))
        return 0
    print("\n".join(steps(result, latex=args.latex)))
    return 0


#: the highest order of the slow manifold (derive.asymptotics.MAX_ORDER, without importing
#: sympy when the CLI starts; tests/derive/test_asymptotics.py checks they agree)
MAX_ORDER = 8


def register(sub) -> None:
    p = sub.add_parser("asymptotics", help="the large-speed expansion of a law: slow manifold, "
                       "averaged equation, growth law and region of acceleration, derived "
                       "symbolically (exit 1 with one line where it does not apply)")
    p.add_argument("law", help="a shipped law name or a path to a .toml file")
    p.add_argument("--form", choices=("dimensional", "dimensionless"),
                   help="default: dimensionless where the law declares it")
    p.add_argument("--order", type=number_option("--order", positive=True, whole=True,
                                                 most=MAX_ORDER), default=4,
                   help="the highest order of the slow manifold tried (default 4, at most 8); "
                   "the expansion stops at the first order with a non-zero mean")
    p.add_argument("--assume", action="append", metavar="REL",
                   help='a relation on the parameters, such as "delta > 0" or "0 < mu < 1" '
                   "(repeatable): used to decide signs, and said in the result")
    p.add_argument("--latex", action="store_true", help="the expressions in LaTeX")
    p.add_argument("--json", action="store_true",
                   help="every expression as a sympy string, with the regime and the region")
    p.set_defaults(func=cmd_asymptotics)


__all__ = ["cmd_asymptotics", "register"]
