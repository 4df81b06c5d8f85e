"""Robot files a user could write: valid ones, wrong ones, and ones where either a refusal
or acceptance is right.

Rule: a file is *invalid* when it is not UTF-8 TOML, nests absurdly, has an unknown or
missing key, a value of the wrong type, a length, radius, count or limit outside its
documented range (lengths > 0, at most 1000 segments, ``max_bending`` in (0, 4 pi],
``max_bending_deg`` in (0, 720], tendon count >= 2, limits ``low <= 0 <= high``,
nominal lengths within ``length_limits``) or a value that is not finite. It is
*either* when the documentation does not decide (a scalar ``lengths``, a zero bending
or curvature bound, denormal or astronomically large lengths, an infinite bound, a BOM).
"""

from __future__ import annotations

from pathlib import Path

VALID = "valid"
INVALID = "invalid"
EITHER = "either"

_TENDONS = '[tendons]\nradius = 0.01\noffsets = 0.0\ncount = 3\nlimits = [-0.02, 0.02]\n'


def _robot(lengths: str = "[0.1, 0.1]", extra: str = "", table: str = "") -> str:
    return f'name = "campaign robot"\nunit = "m"\nlengths = {lengths}\n{extra}\n{table}'


def robot_files() -> dict[str, tuple[bytes, str]]:
    """Name -> (file content, VALID / INVALID / EITHER)."""
    t: dict[str, tuple[str | bytes, str]] = {
        "plain": (_robot(), VALID),
        "tendons": (_robot(extra="max_bending = 1.5", table=_TENDONS), VALID),
        "bellows-extensible": (_robot(extra="length_limits = [0.05, 0.15]", table=(
            "[bellows]\nradius = 0.01\ncount = 3\n")), VALID),
        "max_bending_deg 120": (_robot(extra="max_bending_deg = 120"), VALID),
        "max_bending 12.5 rad": (_robot(extra="max_bending = 12.5"), VALID),
        "per-segment bending": (_robot(extra="max_bending = [1.0, 2.0]"), VALID),
        "CRLF lines": (_robot().replace("\n", "\r\n"), VALID),
        # a label has at most ccik.robot.MAX_LABEL characters (documented)
        "long name": (_robot().replace("campaign robot", "r" * 100_000), INVALID),
        "name of 1000 characters": (_robot().replace("campaign robot", "r" * 1000), VALID),
        "not UTF-8": (b'name = "\xff\xfe"\nlengths = [0.1, 0.1]\n', INVALID),
        "latin-1 comment": (b"# caf\xe9\nlengths = [0.1, 0.1]\n", INVALID),
        "binary": (bytes(range(256)) * 8, INVALID),
        "empty": ("", INVALID),
        "comments only": ("# nothing\n", INVALID),
        "deep arrays": ("lengths = [0.1]\nx = " + "[" * 100_000 + "]" * 100_000 + "\n",
                        INVALID),
        "deep inline tables": ("lengths = [0.1]\nx = " + "{a = " * 50_000 + "1"
                               + "}" * 50_000 + "\n", INVALID),
        "deep lengths": ("lengths = " + "[" * 200 + "0.1" + "]" * 200 + "\n", INVALID),
        "over 1 MiB": (_robot("[" + ", ".join(["0.1"] * 250_000) + "]"), INVALID),
        "1e6 segments": (_robot("[" + ",".join(["1"] * 1_000_000) + "]"), INVALID),
        "2000 segments": (_robot("[" + ", ".join(["0.1"] * 2000) + "]"), INVALID),
        "invalid TOML": ("lengths = [0.1, 0.1\n", INVALID),
        "duplicate key": (_robot() + "lengths = [0.2]\n", INVALID),
        "unknown key": (_robot(extra="colour = 'red'"), INVALID),
        "misspelt lengths": ('lenghts = [0.1, 0.1]\n', INVALID),
        "unknown table": (_robot(table="[motors]\ncount = 3\n"), INVALID),
        "unknown tendon key": (_robot(table=_TENDONS + "tension = 3\n"), INVALID),
        "array of tables": ("[[robot]]\nlengths = [0.1]\n", INVALID),
        "lengths string": (_robot('"0.1"'), INVALID),
        "lengths bools": (_robot("[true, true]"), INVALID),
        "lengths empty": (_robot("[]"), INVALID),
        "lengths nested": (_robot("[[0.1], [0.1]]"), INVALID),
        "lengths mixed": (_robot('[0.1, "a"]'), INVALID),
        "lengths table": (_robot("{a = 0.1}"), INVALID),
        "lengths date": (_robot("[1979-05-27, 1979-05-28]"), INVALID),
        "lengths scalar": (_robot("0.1"), EITHER),
        "lengths negative": (_robot("[-0.1, 0.1]"), INVALID),
        "lengths zero": (_robot("[0.0, 0.1]"), INVALID),
        "lengths -0.0": (_robot("[-0.0, 0.1]"), INVALID),
        "lengths nan": (_robot("[nan, 0.1]"), INVALID),
        "lengths inf": (_robot("[inf, 0.1]"), INVALID),
        "lengths -inf": (_robot("[-inf, 0.1]"), INVALID),
        "lengths denormal": (_robot("[1e-320, 1e-320]"), EITHER),
        "lengths 1e-300": (_robot("[1e-300, 1e-300]"), EITHER),
        "lengths 1e300": (_robot("[1e300, 1e300]"), EITHER),
        "lengths 1e308 sum overflows": (_robot("[1.5e308, 1.5e308]"), INVALID),
        "lengths huge integer": (_robot("[100000000000000000000000000000, 1]"), EITHER),
        "lengths 2**64 integer": (_robot("[18446744073709551616]"), EITHER),
        "max_bending 120 (degrees meant)": (_robot(extra="max_bending = 120"), INVALID),
        "max_bending 12.6": (_robot(extra="max_bending = 12.6"), INVALID),
        "max_bending -1": (_robot(extra="max_bending = -1.0"), INVALID),
        "max_bending 0": (_robot(extra="max_bending = 0.0"), EITHER),
        "max_bending nan": (_robot(extra="max_bending = nan"), INVALID),
        "max_bending inf": (_robot(extra="max_bending = inf"), EITHER),
        "max_bending string": (_robot(extra='max_bending = "90 deg"'), INVALID),
        "max_bending bool": (_robot(extra="max_bending = true"), INVALID),
        "max_bending wrong count": (_robot(extra="max_bending = [1.0, 1.0, 1.0]"), INVALID),
        "max_bending and _deg": (_robot(extra="max_bending = 1.0\nmax_bending_deg = 60"),
                                 INVALID),
        "max_bending_deg 1e300": (_robot(extra="max_bending_deg = 1e300"), INVALID),
        "max_bending_deg 721": (_robot(extra="max_bending_deg = 721"), INVALID),
        "max_bending_deg nan": (_robot(extra="max_bending_deg = nan"), INVALID),
        "max_bending_deg string": (_robot(extra='max_bending_deg = "x"'), INVALID),
        "max_bending_deg bool": (_robot(extra="max_bending_deg = true"), INVALID),
        "max_bending_deg mixed list": (_robot(extra='max_bending_deg = [90, "x"]'), INVALID),
        "max_bending_deg table": (_robot(extra="max_bending_deg = {a = 1}"), INVALID),
        "max_curvature 0": (_robot(extra="max_curvature = 0.0"), EITHER),
        "max_curvature -1": (_robot(extra="max_curvature = -1.0"), INVALID),
        "max_curvature nan": (_robot(extra="max_curvature = nan"), INVALID),
        "max_curvature string": (_robot(extra='max_curvature = "x"'), INVALID),
        "max_curvature 1e300": (_robot(extra="max_curvature = 1e300"), VALID),
        "length_limits reversed": (_robot(extra="length_limits = [0.15, 0.05]"), INVALID),
        "length_limits exclude nominal": (_robot(extra="length_limits = [0.2, 0.3]"),
                                          INVALID),
        "length_limits negative": (_robot(extra="length_limits = [-1.0, 1.0]"), INVALID),
        "length_limits zero low": (_robot(extra="length_limits = [0.0, 1.0]"), INVALID),
        "length_limits nan": (_robot(extra="length_limits = [nan, 1.0]"), INVALID),
        "length_limits one number": (_robot(extra="length_limits = [[0.1]]"), INVALID),
        "length_limits string": (_robot(extra='length_limits = "0.05-0.15"'), INVALID),
        "length_limits 1e300": (_robot(extra="length_limits = [0.05, 1e300]"), EITHER),
        "tendons radius 0": (_robot(table=_TENDONS.replace("0.01", "0.0", 1)), INVALID),
        "tendons radius negative": (_robot(table=_TENDONS.replace("0.01", "-0.01", 1)),
                                    INVALID),
        "tendons radius nan": (_robot(table=_TENDONS.replace("0.01", "nan", 1)), INVALID),
        "tendons radius string": (_robot(table=_TENDONS.replace("0.01", '"r"', 1)), INVALID),
        "tendons radius 1e300": (_robot(table=_TENDONS.replace("0.01", "1e300", 1)), EITHER),
        "tendons count 0": (_robot(table=_TENDONS.replace("count = 3", "count = 0")),
                            INVALID),
        "tendons count 1": (_robot(table=_TENDONS.replace("count = 3", "count = 1")),
                            INVALID),
        "tendons count -1": (_robot(table=_TENDONS.replace("count = 3", "count = -1")),
                             INVALID),
        "tendons count 10**7": (_robot(table=_TENDONS.replace("count = 3",
                                                              "count = 10000000")), INVALID),
        "tendons count 2.5": (_robot(table=_TENDONS.replace("count = 3", "count = 2.5")),
                              INVALID),
        "tendons count string": (_robot(table=_TENDONS.replace("count = 3", 'count = "3"')),
                                 INVALID),
        "tendons count bool": (_robot(table=_TENDONS.replace("count = 3", "count = true")),
                               INVALID),
        "tendons limits reversed": (_robot(table=_TENDONS.replace("[-0.02, 0.02]",
                                                                  "[0.02, -0.02]")), INVALID),
        "tendons limits exclude 0": (_robot(table=_TENDONS.replace("[-0.02, 0.02]",
                                                                   "[0.01, 0.02]")), INVALID),
        "tendons limits nan": (_robot(table=_TENDONS.replace("[-0.02, 0.02]", "[nan, 0.02]")),
                               INVALID),
        "tendons offsets wrong count": (_robot(table=_TENDONS.replace(
            "offsets = 0.0", "offsets = [0.0, 1.0, 2.0]")), INVALID),
        "tendons offsets string": (_robot(table=_TENDONS.replace("offsets = 0.0",
                                                                 'offsets = "x"')), INVALID),
        "tendons offsets inf": (_robot(table=_TENDONS.replace("offsets = 0.0",
                                                              "offsets = inf")), INVALID),
        "tendons missing radius": (_robot(table="[tendons]\ncount = 3\n"), INVALID),
        "tendons not a table": (_robot(extra="tendons = 3"), INVALID),
        "tendons and bellows": (_robot(table=_TENDONS + "[bellows]\nradius = 0.01\n"),
                                INVALID),
        "name integer": (_robot().replace('name = "campaign robot"', "name = 5"), INVALID),
        "unit list": (_robot().replace('unit = "m"', "unit = [1]"), INVALID),
        "BOM": (b"\xef\xbb\xbf" + _robot().encode(), EITHER),
    }
    return {k: (v.encode() if isinstance(v, str) else v, kind) for k, (v, kind) in t.items()}


def write_robot_files(folder: Path) -> dict[str, tuple[Path, str]]:
    """Write :func:`robot_files` into ``folder``; name -> (path, kind)."""
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for i, (name, (content, kind)) in enumerate(robot_files().items()):
        path = folder / f"{i:03d}-{''.join(c if c.isalnum() else '-' for c in name)}.toml"
        path.write_bytes(content)
        out[name] = (path, kind)
    return out
