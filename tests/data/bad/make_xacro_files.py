"""Write the hostile xacro files of this folder (``xacro-*.xacro``), each an attack of issue 26
that a robot file must not get through: run code, read files or the environment, or expand
without bound. Run ``python tests/data/bad/make_xacro_files.py``; the output is deterministic.
The cases that need a FIFO or a file of many megabytes are built by
tests/model/test_xacro_attacks.py in a temporary folder instead.

Each is a ``<robot>`` of one link: every attack is refused before the chain is read.
"""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).parent
MARKER = "stiffmap-xacro-marker"  # what the code attacks would create in the working folder

HEAD = '<?xml version="1.0"?>\n<robot name="{name}" xmlns:xacro="http://wiki.ros.org/xacro">\n'
TAIL = '  <link name="base_link"/>\n</robot>\n'


def _robot(body: str, name: str = "attack") -> str:
    return HEAD.format(name=name) + body + TAIL


FILES = {
    # code in a property, run by $(eval ${p}) (xacro: Python's eval with real builtins)
    "xacro-eval-property.xacro": _robot(
        f"  <xacro:property name=\"p\" value=\"open('{MARKER}', 'w').write('x')\"/>\n"
        '  <material name="$(eval ${p})"/>\n'
    ),
    # ${...} reaching subprocess through python.type's subclasses (xacro filters names only)
    "xacro-subclasses.xacro": _robot(
        "  <material name=\"${[c for c in python.vars(python.type)['__subclasses__'](python.type)"
        f"[0]) if 'Popen' in str(c)][0](['touch', '{MARKER}'])}}\"/>\n".replace(
            "(python.type)[0])", "(python.object)"
        )
    ),
    # the same by a call of vars() on type, without a comprehension
    "xacro-vars-type.xacro": _robot(
        "  <material name=\"${python.vars(python.type)['__subclasses__'](python.object)}\"/>\n"
    ),
    # a file's content as the robot's name
    "xacro-load-yaml-passwd.xacro": _robot("", name="${xacro.load_yaml('/etc/passwd')}"),
    # an include outside the robot's folder and the packages search path
    "xacro-include-outside.xacro": _robot('  <xacro:include filename="/etc/hostname"/>\n'),
    # the environment into the outputs
    "xacro-env.xacro": _robot("", name="$(env HOME)"),
    "xacro-optenv.xacro": _robot("", name="robot$(optenv HOME)"),
    # results too large to build
    "xacro-huge-string.xacro": _robot("", name="${'x' * (4 * 10**9)}"),
    "xacro-huge-power.xacro": _robot("", name="${10**10**8}"),
    "xacro-11mb-attribute.xacro": _robot("", name="${'x' * 11000000}"),
    # an attribute of 11 MB built from joined texts, never by one expression
    "xacro-11mb-joined.xacro": _robot(
        '  <xacro:property name="p0" value="xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx"/>\n'
        + "".join(
            f'  <xacro:property name="p{i}" value="${{p{i - 1}}}${{p{i - 1}}}"/>\n'
            for i in range(1, 19)
        )
        + '  <material name="${p18}"/>\n'
    ),
    # 10^9 macro expansions: a macro calling itself, and one doubling 30 times
    "xacro-macro-recursion.xacro": _robot(
        '  <xacro:macro name="m"><xacro:m/></xacro:macro>\n  <xacro:m/>\n'
    ),
    "xacro-macro-doubling.xacro": _robot(
        '  <xacro:macro name="m" params="n">\n'
        '    <xacro:if value="${n > 0}"><xacro:m n="${n - 1}"/><xacro:m n="${n - 1}"/></xacro:if>\n'
        "  </xacro:macro>\n"
        '  <xacro:m n="30"/>\n'
    ),
}


def main() -> None:
    for name, text in FILES.items():
        (HERE / name).write_text(text)


if __name__ == "__main__":
    main()
