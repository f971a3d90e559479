"""A robot file never runs code, reads outside its folder and packages, reads the environment
unasked, or expands without bound (issue 26): the hostile files of tests/data/bad/xacro-*
(made by make_xacro_files.py) and the FIFO and many-megabyte cases built here, each refused
in one line with exit status 2 through ``robot show`` and through a study, nothing written."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pytest

from stiffmap.cli import main
from stiffmap.errors import InputError
from stiffmap.model.ros import expand_xacro, xacro_environment

BAD = Path(__file__).parents[1] / "data" / "bad"
MARKER = "stiffmap-xacro-marker"

#: file -> a part of its one-line message
REFUSED = {
    "xacro-eval-property.xacro": "line 3: the name 'open' is not defined: in the expression",
    "xacro-subclasses.xacro": "line 3: a comprehension is not supported",
    "xacro-vars-type.xacro": "line 3: no 'vars' in 'python'",
    "xacro-load-yaml-passwd.xacro": "the YAML file '/etc/passwd' lies outside the robot file's "
    "folder and the packages search path",
    "xacro-include-outside.xacro": "the included file '/etc/hostname' lies outside the robot "
    "file's folder",
    "xacro-env.xacro": "line 2: $(env HOME) reads the environment variable 'HOME', which is "
    "not allowed",
    "xacro-huge-string.xacro": "line 2: a repetition of 1 characters or items 4,000,000,000 "
    "times (more than 1,048,576, the limit)",
    "xacro-huge-power.xacro": "line 2: an integer power of more than 4096 bits (the limit)",
    "xacro-11mb-attribute.xacro": "a repetition of 1 characters or items 11,000,000 times",
    "xacro-11mb-joined.xacro": "an attribute or text of more than 1,048,576 characters after "
    "expansion (the limit)",
    "xacro-macro-recursion.xacro": "macro calls nested more than 100 deep (the limit",
    "xacro-macro-doubling.xacro": "the expansion needs more than 5,000,000 steps",
}


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_every_hostile_xacro_file_is_in_the_table() -> None:
    kept = {p.name for p in BAD.glob("xacro-*.xacro")}
    assert kept == set(REFUSED) | {"xacro-optenv.xacro"}


@pytest.mark.timeout(120)
@pytest.mark.parametrize("name", sorted(REFUSED))
def test_a_hostile_xacro_is_refused_by_robot_show_and_by_a_study(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)  # where the code attacks would write their marker
    bad = BAD / name
    assert main(["robot", "show", str(bad)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert REFUSED[name] in line
    assert line.startswith("stiffmap: error: ") and (str(bad) in line or "/etc/" in line)
    assert "root:" not in line and os.environ.get("HOME", "/nonexistent") not in line
    study = work / "study.toml"
    study.write_text(f'[robot]\nurdf = "{bad}"\nstiffness = [1e6, 1e6, 1e6, 1e5, 1e5, 1e5]\n'
                     '[[study]]\nname = "s"\n')  # fmt: skip
    assert main(["study", str(study), "--out", str(work / "out")]) == 2
    assert REFUSED[name] in _one_line(capsys.readouterr().err)
    assert sorted(p.name for p in work.iterdir()) == ["study.toml"]  # no marker, no output
    assert not (BAD / MARKER).exists()


@pytest.mark.timeout(120)
@pytest.mark.parametrize("name", ["xacro-eval-property.xacro", "xacro-subclasses.xacro"])
def test_identify_plan_refuses_the_code_attacks(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    monkeypatch.chdir(tmp_path)
    args = ["identify", str(BAD / name), "--plan", "--noise-mm", "0.05", "--out", "out"]
    assert main(args) == 2
    assert REFUSED[name] in _one_line(capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []


def test_optenv_gives_its_default_unless_the_variable_is_allowed(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("HOME", "/home/secret")
    text = expand_xacro(BAD / "xacro-optenv.xacro")
    assert '<robot name="robot">' in text and "secret" not in text
    with xacro_environment(["HOME"]):
        assert '<robot name="robot/home/secret">' in expand_xacro(BAD / "xacro-optenv.xacro")
    with xacro_environment(["HOME"]):
        assert '<robot name="/home/secret">' in expand_xacro(BAD / "xacro-env.xacro")
    with pytest.raises(InputError, match="reads the environment variable 'HOME'"):
        expand_xacro(BAD / "xacro-env.xacro")  # the allowance ended with the block


def test_the_environment_is_refused_through_eval_of_a_property_too(tmp_path: Path) -> None:
    top = tmp_path / "top.xacro"
    top.write_text(_robot('<xacro:property name="p" value="env(\'HOME\')"/>'
                          '<material name="$(eval ${p})"/>'))  # fmt: skip
    with pytest.raises(InputError, match=r"reads the environment variable 'HOME', which is not"):
        expand_xacro(top)


def test_the_study_and_the_cli_allow_named_variables(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    monkeypatch.setenv("ARM_PREFIX", "r1_")
    arm = tmp_path / "arm.xacro"
    arm.write_text(_ARM.replace('prefix="r1_"', 'prefix="$(env ARM_PREFIX)"'))
    assert main(["robot", "show", str(arm)]) == 2
    assert "'ARM_PREFIX', which is not allowed" in _one_line(capsys.readouterr().err)
    assert main(["robot", "show", str(arm), "--xacro-env", "ARM_PREFIX"]) == 0
    assert "r1_base_link -> r1_tool0" in capsys.readouterr().out
    study = tmp_path / "study.toml"
    lines = (f'[robot]\nurdf = "{arm}"\nstiffness = [1e6, 1e6, 1e6, 1e5, 1e5, 1e5]\n'
             '{env}[[study]]\nname = "s"\nangles = [0]\n'
             '[study.path]\nkind = "zigzag"\nlength = 50.0\nwidth = 50.0\nheight = 10.0\n'
             'layer = 10.0\ntrack_width = 20.0\noverlap = 0.3\n'
             '[study.placements]\nkind = "grid"\nx = [200.0, 300.0]\ny = [0.0, 100.0]\n'
             'z = [0.0, 100.0]\ncube = 100.0\n')  # fmt: skip
    study.write_text(lines.format(env='xacro_env = ["ARM_PREFIX"]\n'))
    from stiffmap.study import load_study

    assert load_study(study).robot.description.endswith("r1_base_link -> r1_tool0")
    study.write_text(lines.format(env='xacro_env = "ARM_PREFIX"\n'))
    with pytest.raises(InputError, match="xacro_env: expected a list of environment"):
        load_study(study)


def _arm_file() -> str:
    """A small six-joint arm in xacro (used by the tests that need a file that loads)."""
    joints = []
    parent = "${prefix}base_link"
    for i in range(1, 7):
        axis = "0 0 1" if i in (1, 4, 6) else "0 1 0"
        joints.append(
            f'  <link name="${{prefix}}link_{i}"/>\n'
            f'  <joint name="${{prefix}}joint_{i}" type="revolute">\n'
            f'    <parent link="{parent}"/><child link="${{prefix}}link_{i}"/>\n'
            f'    <origin xyz="0 0 ${{0.1 * {i}}}" rpy="0 0 0"/><axis xyz="{axis}"/>\n'
            f'    <limit lower="${{radians(-170)}}" upper="${{radians(170)}}" effort="0" '
            'velocity="1"/>\n  </joint>\n'
        )
        parent = f"${{prefix}}link_{i}"
    body = "".join(joints)
    return (
        '<?xml version="1.0"?>\n<robot name="arm" xmlns:xacro="http://wiki.ros.org/xacro">\n'
        '  <xacro:macro name="arm" params="prefix">\n'
        '  <link name="${prefix}base_link"/>\n' + body + '  <link name="${prefix}tool0"/>\n'
        '  <joint name="${prefix}flange" type="fixed"><parent link="' + parent + '"/>'
        '<child link="${prefix}tool0"/></joint>\n'
        "  </xacro:macro>\n"
        '  <xacro:arm prefix="r1_"/>\n</robot>\n'
    )


_ARM = _arm_file()


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


@pytest.mark.timeout(60)
def test_a_fifo_include_is_refused_without_blocking(tmp_path: Path) -> None:
    _fifo(tmp_path / "part.xacro")
    top = tmp_path / "top.xacro"
    top.write_text(_robot('<xacro:include filename="part.xacro"/>'))
    with pytest.raises(InputError) as info:
        expand_xacro(top)
    assert str(info.value) == (
        f"{tmp_path / 'part.xacro'}: a FIFO (named pipe), not a regular file: expected a xacro file"
    )


@pytest.mark.timeout(60)
def test_a_fifo_yaml_is_refused_without_blocking(tmp_path: Path) -> None:
    _fifo(tmp_path / "data.yaml")
    top = tmp_path / "top.xacro"
    top.write_text(_robot("", name="${xacro.load_yaml('data.yaml')['name']}"))
    with pytest.raises(InputError, match=r"data.yaml: a FIFO \(named pipe\), not a regular file"):
        expand_xacro(top)


@pytest.mark.timeout(60)
def test_a_fifo_package_xml_is_refused_without_blocking(tmp_path: Path) -> None:
    package = tmp_path / "ws" / "arm_support"
    package.mkdir(parents=True)
    _fifo(package / "package.xml")
    top = tmp_path / "top.xacro"
    top.write_text(_robot('<xacro:include filename="$(find arm_support)/a.xacro"/>'))
    with pytest.raises(InputError, match=r"package.xml: a FIFO \(named pipe\), not a regular"):
        expand_xacro(top, packages=[tmp_path / "ws"])


@pytest.mark.timeout(120)
def test_an_include_over_the_byte_cap_is_refused(tmp_path: Path) -> None:
    big = tmp_path / "big.xacro"
    filler = b"<!--" + b"x" * (18_600_000) + b"-->"
    big.write_bytes(b'<robot xmlns:xacro="http://wiki.ros.org/xacro">' + filler + b"</robot>")
    top = tmp_path / "top.xacro"
    top.write_text(_robot('<xacro:include filename="big.xacro"/>'))
    with pytest.raises(InputError) as info:
        expand_xacro(top)
    assert str(info.value) == (
        f"{big}: {big.stat().st_size:,} bytes: expected a xacro file of at most "
        "16,777,216 bytes (16 MiB)"
    )


@pytest.mark.timeout(120)
def test_the_files_of_one_expansion_share_a_byte_cap(tmp_path: Path) -> None:
    filler = b"<!--" + b"x" * 12_000_000 + b"-->"
    for i in range(3):
        (tmp_path / f"part{i}.xacro").write_bytes(b"<robot>" + filler + b"</robot>")
    top = tmp_path / "top.xacro"
    top.write_text(_robot("".join(f'<xacro:include filename="part{i}.xacro"/>' for i in range(3))))
    with pytest.raises(InputError, match="the files of this expansion hold more than 33,554,432"):
        expand_xacro(top)


@pytest.mark.timeout(60)
def test_a_file_of_too_many_elements_is_refused_before_its_dom_is_built(tmp_path: Path) -> None:
    top = tmp_path / "top.xacro"
    top.write_text(_robot("<xacro:property name='p' value='1'/>" + "<a/>" * 150_000))
    with pytest.raises(InputError) as info:
        expand_xacro(top)
    assert str(info.value) == (
        f"{top}: more than 100,000 XML elements read or processed (the limit)"
    )


def test_comments_of_a_xacro_file_are_dropped_and_the_rest_kept(tmp_path: Path) -> None:
    top = tmp_path / "top.xacro"
    top.write_text(_robot("<!--a--><link name='l1'/><!--b--><!--c--><link name='l2'/><!--d-->"))
    text = expand_xacro(top)
    assert "<!--a-->" not in text and "<!--d-->" not in text
    assert text.index('name="l1"') < text.index('name="l2"') < text.index('name="base_link"')


def test_a_symlink_out_of_the_folder_is_refused(tmp_path: Path) -> None:
    (tmp_path / "link.xacro").symlink_to("/etc/hostname")
    top = tmp_path / "top.xacro"
    top.write_text(_robot('<xacro:include filename="link.xacro"/>'))
    with pytest.raises(
        InputError,
        match=re.escape("link.xacro' (it leads to '/etc/hostname') lies outside the robot file's"),
    ):
        expand_xacro(top)


def test_an_include_pattern_is_expanded_only_below_the_allowed_folders(tmp_path: Path) -> None:
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "a.xacro").write_text('<robot><link name="from_a"/></robot>')
    top = tmp_path / "top.xacro"
    top.write_text(_robot('<xacro:include filename="parts/*.xacro"/>'))
    assert '<link name="from_a"/>' in expand_xacro(top)
    top.write_text(_robot('<xacro:include filename="/etc/*/*"/>'))
    with pytest.raises(InputError, match="the include pattern's folder '/etc' lies outside"):
        expand_xacro(top)


def test_includes_and_yaml_below_the_packages_are_read(tmp_path: Path) -> None:
    package = tmp_path / "ws" / "arm_support"
    (package / "config").mkdir(parents=True)
    (package / "package.xml").write_text("<package><name>arm_support</name></package>")
    (package / "config" / "arm.yaml").write_text("name: arm7\nangle: !degrees 90\n")
    (package / "a.xacro").write_text(
        '<robot xmlns:xacro="http://wiki.ros.org/xacro">'
        '<xacro:property name="cfg" value="${xacro.load_yaml(\'$(find arm_support)/config/'
        "arm.yaml')}\"/></robot>"
    )
    top = tmp_path / "elsewhere" / "top.xacro"
    top.parent.mkdir()
    top.write_text(_robot('<xacro:include filename="$(find arm_support)/a.xacro"/>'
                          '<link name="${cfg.name}_${cfg[\'angle\'] * 2}"/>'))  # fmt: skip
    text = expand_xacro(top, packages=[tmp_path / "ws"])
    assert '<link name="arm7_3.141592653589793"/>' in text


def _robot(body: str, name: str = "r") -> str:
    return (f'<?xml version="1.0"?>\n<robot name="{name}" '
            f'xmlns:xacro="http://wiki.ros.org/xacro">\n{body}\n<link name="base_link"/>\n'
            "</robot>\n")  # fmt: skip


def test_the_hostile_files_are_what_their_generator_writes(tmp_path: Path) -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_xacro", BAD / "make_xacro_files.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.HERE = tmp_path
    module.main()
    for path in tmp_path.iterdir():
        assert path.read_bytes() == (BAD / path.name).read_bytes(), path.name
    shutil.rmtree(tmp_path)
