"""One exception type for bad input, so the CLI and nodes can report it without a traceback."""


class InputError(ValueError):
    """Bad input: the message names the file, field or parameter at fault."""


def require(condition: bool, message: str) -> None:
    """Raise InputError(message) unless condition holds."""
    if not condition:
        raise InputError(message)


def refuse_unknown(names, known, label: str) -> None:
    """Raise InputError if any of names is not in known, naming each with its nearest known names:
    a misspelt parameter must not run the defaults in silence (a wrong study that looks right)."""
    import difflib
    known = sorted(known)
    unknown = sorted(set(names) - set(known))
    if not unknown:
        return
    parts = []
    for name in unknown:
        near = difflib.get_close_matches(name, known, n=3)
        parts.append(f'{name!r} (did you mean {" or ".join(near)}?)' if near else repr(name))
    raise InputError(f'{label}: unknown parameter{"s" if len(unknown) > 1 else ""} {", ".join(parts)}; '
                     f'known: {", ".join(known)}')
