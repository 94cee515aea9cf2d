"""Result files keep the result of other code they replaced (biped_cli.results), which the
benchmark page prints beside each figure (bench/report.py)."""
from __future__ import annotations

import json

from biped_cli.results import load_previous, previous_path, write_result


def test_a_result_of_other_code_keeps_the_one_it_replaced(tmp_path):
    path = tmp_path / 'sweep_push.json'
    write_result(path, {'revision': 'aaa', 'figure': 8.4})
    assert load_previous(path) is None
    write_result(path, {'revision': 'aaa', 'figure': 8.5})       # the same code again
    assert load_previous(path) is None
    write_result(path, {'revision': 'bbb', 'figure': 10.65})
    assert load_previous(path) == {'revision': 'aaa', 'figure': 8.5}
    write_result(path, {'revision': 'bbb', 'figure': 10.7})      # rerun: the older stays
    assert load_previous(path)['figure'] == 8.5
    assert json.loads(path.read_text())['figure'] == 10.7
    assert previous_path(path).name == 'sweep_push.previous.json'


def test_an_unreadable_result_is_replaced_without_a_previous(tmp_path):
    path = tmp_path / 'all.json'
    path.write_text('{not json')
    write_result(path, {'revision': 'ccc'})
    assert load_previous(path) is None and json.loads(path.read_text()) == {'revision': 'ccc'}
