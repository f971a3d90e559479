"""URDF numbers and size (issue 26): vectors of exactly three plain decimals, no NumPy warning
for a value refused, and parsing linear in the number of links (10⁵ fixed links under a
1 GiB address-space ceiling).
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

from stiffmap.errors import InputError
from stiffmap.model.urdf import read_urdf_chain
from urdf_writer import nachi_urdf

MOUNT = '<origin xyz="0.012 -0.03 0.15" rpy="0.0 -0.0 0.7"/>'


@pytest.fixture(scope="module")
def nachi_text(tmp_path_factory) -> str:
    text = nachi_urdf(tmp_path_factory.mktemp("urdf") / "nachi.urdf").read_text()
    assert MOUNT in text
    return text


@pytest.mark.parametrize(
    ("new", "where", "got"),
    [
        ('<origin xyz="0.012 -0.03 0.15 7" rpy="0 0 0.7"/>', "joint 'mount': <origin xyz>",
         "3 finite numbers (plain decimals), got '0.012 -0.03 0.15 7'"),
        ('<origin xyz="0.012 -0.03" rpy="0 0 0.7"/>', "joint 'mount': <origin xyz>",
         "3 finite numbers (plain decimals), got '0.012 -0.03'"),
        ('<origin xyz="0.012 -0.03 0.15" rpy="inf 0 0"/>', "joint 'mount': <origin rpy>",
         "3 finite numbers (plain decimals), got 'inf 0 0'"),
        ('<origin xyz="1_000 0 0" rpy="0 0 0"/>', "joint 'mount': <origin xyz>",
         "3 finite numbers (plain decimals), got '1_000 0 0'"),
        ('<origin xyz="0x1 0 0" rpy="0 0 0"/>', "joint 'mount': <origin xyz>",
         "3 finite numbers (plain decimals), got '0x1 0 0'"),
        ('<origin xyz="nan 0 0" rpy="0 0 0"/><axis xyz="1 0"/>', "joint 'mount': <origin xyz>",
         "3 finite numbers (plain decimals), got 'nan 0 0'"),
        ('<origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0"/>', "joint 'mount': <axis xyz>",
         "3 finite numbers (plain decimals), got '1 0'"),
        ('<origin xyz="0 0 0" rpy="0 0 0"/><limit lower="-1e999" upper="1"/>',
         "joint 'mount': <limit lower>", "a finite number (plain decimals), got '-1e999'"),
    ],
)  # fmt: skip
def test_a_joint_number_out_of_syntax_is_refused_naming_the_joint(
    nachi_text: str, tmp_path: Path, new: str, where: str, got: str
) -> None:
    path = tmp_path / "bad.urdf"
    path.write_text(nachi_text.replace(MOUNT, new))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # no NumPy warning on the way
        with pytest.raises(InputError) as info:
            read_urdf_chain(path)
    assert str(info.value) == f"{path}: {where}: expected {got}"


def test_a_visual_origin_of_four_numbers_names_its_link(nachi_text: str, tmp_path: Path) -> None:
    path = tmp_path / "bad.urdf"
    link = '<link name="link_3"/>'
    assert link in nachi_text
    visual = ('<link name="link_3"><visual><origin xyz="0 0 0 1"/><geometry><box size="1 1 1"/>'
              "</geometry></visual></link>")  # fmt: skip
    path.write_text(nachi_text.replace(link, visual))
    with pytest.raises(InputError) as info:
        read_urdf_chain(path)
    assert str(info.value) == (
        f"{path}: link 'link_3': <visual><origin xyz>: expected 3 finite numbers (plain "
        "decimals), got '0 0 0 1'"
    )


def test_plain_decimals_in_every_spelling_read(nachi_text: str, tmp_path: Path) -> None:
    reference = tmp_path / "ref.urdf"
    reference.write_text(nachi_text)
    spelled = tmp_path / "spelled.urdf"
    spelled.write_text(
        nachi_text.replace(MOUNT, '<origin xyz=" 1.2e-2  -.03 15E-2 " rpy="0. -0 .7"/>')
    )
    a, b = read_urdf_chain(reference).chain, read_urdf_chain(spelled).chain
    np.testing.assert_allclose(b.origins, a.origins, atol=1e-12)


N_FIXED = 100_000


def test_ten_to_the_five_fixed_links_parse_under_a_1_gib_address_space_ceiling(
    nachi_text: str, tmp_path: Path
) -> None:
    """10⁵ fixed links after the flange (11 MB, under the 16 MiB cap). Before, the chain search
    copied a list per link: 10⁴ links took 640 MB, 10⁵ past 21 GB. The ceiling is an
    address-space one (``RLIMIT_AS``, as ``ulimit -v``) of 1 GiB."""
    tail = "".join(
        f'<link name="x{i}"/><joint name="f{i}" type="fixed"><parent link="'
        f'{f"x{i - 1}" if i else "link_8"}"/><child link="x{i}"/></joint>'
        for i in range(N_FIXED)
    )
    big = tmp_path / "big.urdf"
    big.write_text(nachi_text.replace("</robot>", tail + "</robot>"))
    assert 10e6 < big.stat().st_size < 16 << 20
    small = tmp_path / "small.urdf"
    small.write_text(nachi_text)
    code = textwrap.dedent(f"""
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, ({1 << 30}, {1 << 30}))
        import numpy as np
        from stiffmap.model.urdf import read_urdf_chain
        big, small = read_urdf_chain(sys.argv[1]), read_urdf_chain(sys.argv[2])
        assert big.tip_link == "x{N_FIXED - 1}", big.tip_link
        np.testing.assert_allclose(big.chain.origins, small.chain.origins, atol=1e-9)
        np.testing.assert_allclose(big.chain.tool, small.chain.tool, atol=1e-9)
        status = open("/proc/self/status").read().split("VmHWM:")[1]
        print(int(status.split()[0]) * 1024)  # peak RSS (ru_maxrss keeps the parent's peak)
    """)
    done = subprocess.run(
        [sys.executable, "-c", code, str(big), str(small)],
        capture_output=True, text=True, timeout=600, env=os.environ.copy(),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert int(done.stdout.split()[-1]) < 1 << 30
