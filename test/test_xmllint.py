# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
XML files are well formed, and both package manifests are valid format 3.

ament_xmllint needs the xmllint binary and fetches the schema over the
network, so this check uses lxml for well-formedness and catkin_pkg (the
parser colcon and rosdep use) for the manifests' contents.
"""

from pathlib import Path

from catkin_pkg.package import parse_package
from lxml import etree
import pytest

ROOT = Path(__file__).resolve().parents[1]
XML_SUFFIXES = {'.xml', '.urdf', '.xacro', '.sdf', '.launch'}
SKIP_DIRS = {'.git', '.venv', 'build', 'install', 'log', '__pycache__', '.pytest_cache'}
MANIFESTS = [ROOT / 'package.xml', ROOT / 'msg_defs' / 'package.xml']


def xml_files():
    """Return the project's XML files, outside build and venv folders."""
    return sorted(
        path for path in ROOT.rglob('*')
        if path.suffix in XML_SUFFIXES and path.is_file()
        and not SKIP_DIRS.intersection(path.relative_to(ROOT).parts))


@pytest.mark.linter
@pytest.mark.xmllint
def test_xml_well_formed():
    files = xml_files()
    assert set(MANIFESTS) <= set(files)
    errors = []
    for path in files:
        try:
            etree.parse(str(path))
        except etree.XMLSyntaxError as error:
            errors.append(f'{path.relative_to(ROOT)}: {error}')
    assert not errors, 'Malformed XML:\n' + '\n'.join(errors)


@pytest.mark.linter
@pytest.mark.xmllint
@pytest.mark.parametrize('manifest', MANIFESTS, ids=lambda path: path.parent.name)
def test_manifest_format3(manifest):
    tree = etree.parse(str(manifest))
    root = tree.getroot()
    assert root.tag == 'package' and root.get('format') == '3'
    models = tree.xpath('/processing-instruction("xml-model")')
    assert any('package_format3.xsd' in node.text for node in models), \
        'package.xml does not declare the format 3 schema'
    # parse_package validates names, version, maintainers, licence and dependencies.
    parse_package(str(manifest.parent))
