# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The batch learner holds out contiguous time blocks, not a random sample (no DDS needed)."""

import logging
import threading

import numpy as np

from snet_ros.nodes._batch_trainer import BatchTrainer
from snet_ros.nodes.learner_node import PARAMS


class _Worker:
    pid = 0

    def __init__(self):
        self.sent = []

    def send(self, op, **fields):
        self.sent.append((op, fields))


class _Host:
    """What BatchTrainer uses of the learner node, with the declared defaults."""

    def __init__(self, **overrides):
        self.params = {p.name: p.default for p in PARAMS} | overrides
        self.lock = threading.Lock()
        self.retina_shape = (3, 3)
        self.generation = 0
        self.max_n_actions = 2
        self.counts = {'n_since_training': 0, 'n_trainings': 0, 'n_train_failures': 0}
        self.worker = _Worker()

    def param(self, name):
        return self.params[name]

    def get_logger(self):
        return logging.getLogger('test_batch_holdout')


def _fill(trainer, n):
    # i0 carries the arrival index, so the sent arrays say which triplets were kept
    for k in range(n):
        i0 = np.full(9, k, dtype=np.float32)
        trainer.buffer.append((i0, i0 + 1, k % 2, np.zeros(4)))


def _request(n, **params):
    host = _Host(**params)
    trainer = BatchTrainer(host, buffer_size=10_000)
    _fill(trainer, n)
    assert trainer.request_training() > 0
    (op, fields), = host.worker.sent
    assert op == 'fit'
    return fields


def test_validation_is_whole_time_blocks_and_boundaries_are_purged():
    fields = _request(500, val_fraction=0.2)
    arrival = fields['I0'][:, 0].astype(int)
    assert np.all(np.diff(arrival) > 0), 'the sent triplets left arrival order'
    val = arrival[fields['val']]
    train = np.setdiff1d(arrival, val)
    # a random 20% of 500 would touch the training set about 160 times; blocks do at most 4
    assert 1 + np.count_nonzero(np.diff(val) > 1) <= 2
    train_set = set(train.tolist())
    for k in val:
        for nb in (k - 1, k + 1):
            assert nb not in train_set, f'validation triplet {k} shares a frame with training'
    assert 0 < 500 - arrival.size <= 4, 'a boundary triplet was not purged'
    assert 95 <= val.size <= 100


def test_the_plateau_rule_is_on_by_default_and_zero_turns_it_off():
    assert _request(50)['params']['plateau_tol'] == 5e-5
    assert _request(50, plateau_tol=0.0)['params']['plateau_tol'] is None


def test_no_validation_below_ten_triplets_or_at_zero_fraction():
    assert _request(8)['val'] is None
    assert _request(100, val_fraction=0.0)['val'] is None


def test_no_validation_on_fewer_than_five_held_out_triplets():
    # 12 triplets make 3 blocks of 4; one block, less its purged triplet, is 3: too few
    fields = _request(12)
    assert fields['val'] is None and len(fields['I0']) == 12
