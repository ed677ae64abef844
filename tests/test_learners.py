"""The learners' maths: ASN, NN actor, critics, SAM, GA, FRL and the agent types."""

import math
import subprocess
import sys

import numpy as np
import pytest

from biped_marl.agents import asn
from biped_marl.agents.agent_types import (AGENT_TYPES, actor_from_dict, get_agent_type, initial_actor,
                                initial_critic, initial_search)
from biped_marl.agents.asn import FuzzyActionNetwork, OddFuzzyActionNetwork, expert_genome
from biped_marl.agents.critics import AHCCritic, FuzzyCritic, critic_from_dict, table4_initial_values
from biped_marl.agents.frl import FRLLearner
from biped_marl.agents.ga import GAConfig, RealCodedGA
from biped_marl.agents.nn_actor import NeuralActor
from biped_marl.agents.paper import (INITIAL_INPUT_CENTRES, INITIAL_OUTPUT_CENTRES_DEG, TABLE3_RULES,
                          TABLE4_RULES)
from biped_marl.agents.sam import StochasticActionModifier


@pytest.fixture
def table3():
    return FuzzyActionNetwork.from_genome(expert_genome())


# ------------------------------------------------------------------ ASN
def test_asn_returns_each_rules_consequent_at_its_antecedent_centres(table3):
    for i, x1 in enumerate(INITIAL_INPUT_CENTRES):
        for j, x2 in enumerate(INITIAL_INPUT_CENTRES):
            expected = INITIAL_OUTPUT_CENTRES_DEG[TABLE3_RULES[i, j]]
            assert table3([x1, x2])[0] == pytest.approx(expected)
            assert table3.act(x1, x2) == pytest.approx(expected)
    assert table3([1.0, -0.5])[0] == pytest.approx(-3.3)  # PM and NS give NS


def test_asn_is_odd_symmetric_monotone_and_close_to_the_linear_law(table3):
    g = np.linspace(-1.2, 1.2, 61)
    x1, x2 = np.meshgrid(g, g, indexing="ij")
    out = table3(np.stack([x1, x2], axis=-1))[..., 0]
    flipped = table3(np.stack([-x1, -x2], axis=-1))[..., 0]
    assert np.allclose(out, -flipped, atol=1e-12)
    assert np.all(np.diff(out, axis=0) <= 1e-12) and np.all(np.diff(out, axis=1) <= 1e-12)
    near = np.abs(x1 + x2) <= 1.0
    inside = near & (np.abs(x1) <= 1) & (np.abs(x2) <= 1)
    assert np.max(np.abs(out[inside] + 6.6 * (x1 + x2)[inside])) < 1.0


def test_asn_vectorised_matches_scalar_and_batches(table3):
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1.3, 1.3, (50, 2))
    batch = table3(obs)
    assert batch.shape == (50, 1)
    assert np.allclose(batch[:, 0], [table3.act(a, b) for a, b in obs])


def test_asn_genome_round_trip_sorts_groups():
    genome = expert_genome()
    genome[[0, 1]] = genome[[1, 0]]  # out of order
    net = FuzzyActionNetwork.from_genome(genome)
    assert np.all(np.diff(net.c1) >= 0)
    again = FuzzyActionNetwork.from_genome(net.genome())
    assert np.array_equal(again.genome(), net.genome())
    assert np.array_equal(actor_from_dict(net.to_dict()).genome(), net.genome())
    exported = net.export()
    assert set(exported) == {"input1_centres", "input2_centres", "output_centres_deg",
                             "rule_table"}
    with pytest.raises(ValueError, match="17"):
        FuzzyActionNetwork.from_genome(np.zeros(16))


def test_the_odd_surface_has_no_offset_and_keeps_the_expert():
    rng = np.random.default_rng(3)
    genome = expert_genome() + rng.uniform(-1, 1, 17) * np.r_[np.full(10, 0.3), np.full(7, 3.0)]
    free = FuzzyActionNetwork.from_genome(genome)
    odd = actor_from_dict(OddFuzzyActionNetwork.from_genome(genome).to_dict())
    assert isinstance(odd, OddFuzzyActionNetwork) and abs(free.act(0.0, 0.0)) > 1e-3
    assert odd.act(0.0, 0.0) == 0.0
    x = rng.uniform(-1.5, 1.5, (400, 2))
    assert np.allclose(odd(x), -odd(-x), atol=1e-12)
    for centres in (odd.c1, odd.c2, odd.c_out):
        assert np.all(np.diff(centres) >= 0) and np.array_equal(centres, -centres[::-1])
    assert np.array_equal(OddFuzzyActionNetwork.from_genome(odd.genome()).genome(), odd.genome())
    # the expert is odd already: both surfaces decode it alike
    assert np.array_equal(OddFuzzyActionNetwork.from_genome(expert_genome()).genome(),
                          expert_genome())
    odd.apply_update(np.full(17, 0.5))  # a shift has no odd part: the update keeps the surface
    assert odd.act(0.0, 0.0) == 0.0


def test_the_law_start_is_the_reference_law_on_its_inner_cells_and_the_expert_stretched():
    from biped_marl.agents.agent_types import expert_linear_gains, start_genome
    from biped_marl.agents.linear_law import REFERENCE_GAINS, LinearLaw, local_gains

    start = FuzzyActionNetwork.from_genome(start_genome("fuzzy", "law"))
    law = LinearLaw(*REFERENCE_GAINS)
    assert local_gains(start) == pytest.approx(REFERENCE_GAINS, abs=1e-9)
    inner = np.stack(np.meshgrid(np.linspace(-1.1, 1.1, 23), np.linspace(-3.3, 3.3, 23)), -1)
    assert np.max(np.abs(start(inner) - law(inner))) < 1e-12
    outer = np.stack(np.meshgrid(np.linspace(-2.2, 2.2, 45), np.linspace(-3.3, 3.3, 23)), -1)
    assert np.max(np.abs(start(outer) - law(outer))) <= 0.1 + 1e-12  # ±10° against ±9.9°
    assert np.array_equal(start.c_out, INITIAL_OUTPUT_CENTRES_DEG)  # Table 3's rules and labels
    # Table 3 is the gain-matched genome of its own gains, and the default start
    assert np.allclose(asn.gain_matched_genome(6.6, 6.6), expert_genome(), atol=1e-15)
    assert np.array_equal(start_genome("fuzzy"), expert_genome())
    # a linear law starts at the same law, or at Table 3's local gains
    assert np.array_equal(start_genome("linear", "law"), REFERENCE_GAINS)
    assert np.array_equal(start_genome("linear"), expert_linear_gains())
    with pytest.raises(ValueError, match="gain_matched_genome needs two finite gains > 0"):
        asn.gain_matched_genome(3.0, 0.0)
    with pytest.raises(ValueError, match="reach_deg must be a finite angle > 0"):
        asn.gain_matched_genome(3.0, 1.0, reach_deg=0.0)
    with pytest.raises(ValueError, match="unknown search start 'pd'"):
        start_genome("fuzzy", "pd")
    with pytest.raises(ValueError, match="search start 'law' has no genome for the 'nn' actor"):
        start_genome("nn", "law")
    for name, genome in (("gafrl-c", start_genome("fuzzy", "law")),
                         ("ga-linear", np.array(REFERENCE_GAINS))):
        ga = initial_search(get_agent_type(name), GAConfig(population=6, init_noise=3.0),
                            np.random.default_rng(0), "law")
        assert np.array_equal(ga.population[0], genome)


def test_the_wide_law_start_is_the_law_out_to_the_swing_limit_along_each_input():
    """"law-wide": the law's gains at the origin, the law itself on every cell of the rule grid
    that its saturation line does not cross, and ±10° along each input alone, where the
    "law" start stops at 6.6°."""
    from biped_marl.agents.agent_types import actor_from_genome, start_genome
    from biped_marl.agents.linear_law import REFERENCE_GAINS, LinearLaw, local_gains

    law = LinearLaw(*REFERENCE_GAINS)
    wide = FuzzyActionNetwork.from_genome(start_genome("fuzzy", "law-wide"))
    narrow = FuzzyActionNetwork.from_genome(start_genome("fuzzy", "law"))
    assert np.allclose(local_gains(wide), REFERENCE_GAINS, atol=1e-9)
    assert np.allclose(wide.c_out, [-10, -10, -5, 0, 5, 10, 10])
    unsaturated = np.stack(np.meshgrid(np.linspace(-5 / 3, 5 / 3, 31),
                                       np.linspace(-5, 5, 31)), -1)  # |3x + y| <= 10
    assert np.max(np.abs(wide(unsaturated) - law(unsaturated))) < 1e-9
    for x1, x2 in ((3.4, 0.0), (-4.0, 0.0), (0.0, 10.5), (0.0, -12.0)):
        assert abs(wide.act(x1, x2) - law.act(x1, x2)) < 1e-9  # both at the ±10° limit
        assert abs(narrow.act(x1, x2)) == pytest.approx(6.6)
    assert np.array_equal(start_genome("linear", "law-wide"), start_genome("linear", "law"))
    odd = actor_from_genome("fuzzy-odd", start_genome("fuzzy", "law-wide"))
    assert np.allclose(odd(unsaturated), wide(unsaturated), atol=1e-12)  # already odd


# ------------------------------------------------------------------ NN actor
def test_nn_actor_round_trip_range_and_batch():
    actor = NeuralActor.random(np.random.default_rng(1))
    obs = np.random.default_rng(2).uniform(-1, 1, (20, 2))
    out = actor(obs)
    assert out.shape == (20, 1) and np.all(np.abs(out) <= 10)
    assert np.allclose(out[:, 0], [actor.act(a, b) for a, b in obs])
    clone = actor_from_dict(actor.to_dict())
    assert np.array_equal(clone(obs), out)


@pytest.mark.parametrize("make", [
    lambda: FuzzyActionNetwork.from_genome(expert_genome() + np.random.default_rng(3).normal(
        0, 0.03, 17)),
    lambda: NeuralActor.random(np.random.default_rng(4)),
])
def test_frl_gradient_matches_finite_differences(make):
    actor = make()
    genome = actor.genome()
    for x1, x2 in [(0.23, -0.41), (-0.77, 0.12), (0.61, 0.68)]:
        analytic = actor.gradient(x1, x2)
        numeric = np.zeros_like(genome)
        h = 1e-6
        for k in range(genome.size):
            up, down = genome.copy(), genome.copy()
            up[k] += h
            down[k] -= h
            numeric[k] = (type(actor).from_genome(up).act(x1, x2)
                          - type(actor).from_genome(down).act(x1, x2)) / (2 * h)
        assert np.allclose(analytic, numeric, atol=1e-5), (x1, x2)


# ------------------------------------------------------------------ AHC critic
def _sigmoid(z):
    return 1 / (1 + np.exp(-z))


def test_ahc_two_step_td_example_by_hand():
    a = np.array([[0.1, -0.2, 0.05], [0.0, 0.1, -0.1], [-0.05, 0.05, 0.0],
                  [0.08, 0.02, -0.03], [-0.1, -0.1, 0.1]])
    b = np.array([0.05, -0.02, 0.01])
    c = np.array([0.1, -0.05, 0.0, 0.02, -0.08])
    critic = AHCCritic(a, b, c, gamma=0.9, beta=0.2, beta_h=0.2)
    x0, x1, x2 = np.array([0.3, -0.2]), np.array([0.1, 0.4]), np.array([-0.5, 0.2])

    def v(a_, b_, c_, x):
        xb = np.append(x, 1.0)
        return b_ @ xb + c_ @ _sigmoid(a_ @ xb)

    # step 1: ordinary transition, r = 0; both v terms with the weights of time t
    r_hat1 = 0.0 + 0.9 * v(a, b, c, x1) - v(a, b, c, x0)
    xb0 = np.append(x0, 1.0)
    y0 = _sigmoid(a @ xb0)
    b1 = b + 0.2 * r_hat1 * xb0
    c1 = c + 0.2 * r_hat1 * y0
    a1 = a + 0.2 * r_hat1 * (y0 * (1 - y0) * np.sign(c))[:, None] * xb0[None, :]
    assert critic.update(x0, 0.0, x1) == pytest.approx(r_hat1)
    assert np.allclose(critic.b, b1) and np.allclose(critic.c, c1) and np.allclose(critic.a, a1)
    # step 2: a failure with r = −1: r̂ = r − v[t, t]
    r_hat2 = -1.0 - v(a1, b1, c1, x1)
    xb1 = np.append(x1, 1.0)
    y1 = _sigmoid(a1 @ xb1)
    assert critic.update(x1, -1.0, x2, failed=True) == pytest.approx(r_hat2)
    assert np.allclose(critic.c, c1 + 0.2 * r_hat2 * y1)
    assert np.allclose(critic.a, a1 + 0.2 * r_hat2 * (y1 * (1 - y1) * np.sign(c1))[:, None]
                       * xb1[None, :])
    # a start state: r̂ = 0 and nothing changes
    before = critic.to_dict()
    assert critic.update(x2, -1.0, x0, start=True) == 0.0
    assert np.array_equal(critic.a, before["a"])


def test_td_error_does_not_mutate_either_critic():
    for critic in (AHCCritic.random(np.random.default_rng(0)),
                   FuzzyCritic.from_table4("crisp")):
        before = {k: np.copy(v) for k, v in critic.to_dict().items() if k != "kind"}
        critic.td_error([0.2, 0.1], -1.0, [0.5, 0.3])
        after = critic.to_dict()
        assert all(np.array_equal(before[k], after[k]) for k in before)


def test_critic_round_trips():
    for critic in (AHCCritic.random(np.random.default_rng(5)), FuzzyCritic.from_table4("fuzzy")):
        clone = critic_from_dict(critic.to_dict())
        assert clone.value([0.3, -0.7]) == critic.value([0.3, -0.7])
        assert all(isinstance(v, np.ndarray) for v in critic.export().values())


# ------------------------------------------------------------------ fuzzy critic
@pytest.mark.parametrize("feedback", ["crisp", "fuzzy"])
def test_fuzzy_critic_initial_values_follow_table4_order(feedback):
    q = table4_initial_values(feedback)
    labels = TABLE4_RULES.reshape(-1)
    values = q.reshape(-1)
    for i in range(9):
        for j in range(9):
            if labels[i] < labels[j]:
                assert values[i] < values[j]
    scale = 1 / (1 - 0.9)
    if feedback == "fuzzy":
        assert q.max() == pytest.approx(scale) and q.min() == pytest.approx(-scale)
    else:
        assert q.max() == pytest.approx(0.0) and q.min() == pytest.approx(-scale)
    critic = FuzzyCritic.from_table4(feedback)
    assert critic.value([0, 0]) > critic.value([0.5, 0.5]) > critic.value([1, 1])
    assert np.allclose(critic.values(np.array([[0, 0], [0.5, 0.5]])),
                       [critic.value([0, 0]), critic.value([0.5, 0.5])])


def test_fuzzy_critic_td_moves_consequents_by_firing_strength():
    critic = FuzzyCritic.from_table4("crisp")
    q0 = critic.q.copy()
    x = [0.25, 0.0]  # half Zero, half Small on |Δzmp|; Zero on the rate
    r_hat = critic.update(x, -1.0, [0.3, 0.1])
    w = np.zeros((3, 3))
    w[0, 0] = w[1, 0] = 0.5
    assert np.allclose(critic.q - q0, 0.2 * r_hat * w)


# ------------------------------------------------------------------ SAM
def test_sam_is_seeded_and_shrinks_with_better_reinforcement():
    a = StochasticActionModifier(np.random.default_rng(9))
    b = StochasticActionModifier(np.random.default_rng(9))
    assert [a.modify(1.0, 0.0) for _ in range(5)] == [b.modify(1.0, 0.0) for _ in range(5)]
    assert a.sigma(0.5) < a.sigma(0.0) < a.sigma(-0.5)
    off = StochasticActionModifier(np.random.default_rng(9), enabled=False)
    assert off.modify(2.5, -1.0) == (2.5, 0.0)
    samples = np.array([a.modify(0.0, 0.0)[0] for _ in range(4000)])
    assert abs(samples.std() - 1.0) < 0.05 and np.all(np.abs(samples) <= 10)


# ------------------------------------------------------------------ GA
def _ga(seed=0, population=100):
    return RealCodedGA.around_expert(GAConfig(population=population), expert_genome(),
                                     asn.GENE_SCALE, np.random.default_rng(seed))


def test_ga_operator_rates_and_magnitudes():
    ga = _ga()
    pairs = crossovers = children = mutations = 0
    fitness = np.random.default_rng(1).random(100)
    for _ in range(60):
        parents = ga.ask()
        ga.tell(fitness)
        e = ga.last_events
        pairs += e["pairs"]
        crossovers += e["crossovers"]
        children += e["children"]
        mutations += e["mutations"]
        # every child differs from some parent mixture by at most one mutation step
        low, high = parents.min(axis=0), parents.max(axis=0)
        slack = asn.GENE_SCALE * 1.0 + 1e-12
        assert np.all(ga.population >= low - slack) and np.all(ga.population <= high + slack)
    assert abs(crossovers / pairs - 0.9) < 0.03
    assert abs(mutations / children - 0.1) < 0.02


def test_ga_same_seed_same_population_and_elitism():
    fitness = np.arange(100, dtype=float)
    a, b = _ga(3), _ga(3)
    best = a.ask()[99].copy()
    assert np.array_equal(a.tell(fitness), b.tell(fitness))
    assert np.array_equal(a.population[0], best)  # the fittest survives unchanged
    assert not np.array_equal(_ga(4).tell(fitness), a.population)


def test_ga_checkpoint_round_trip_continues_identically():
    ga = _ga(7, population=10)
    ga.tell(np.arange(10.0))
    clone = RealCodedGA.from_dict(GAConfig(population=10), ga.to_dict())
    fitness = np.linspace(0, 1, 10)
    assert np.array_equal(ga.tell(fitness), clone.tell(fitness))


@pytest.mark.parametrize("kwargs, match", [
    ({"population": 1}, "population"), ({"crossover_probability": 1.5}, "crossover"),
    ({"mutation_probability": -0.1}, "mutation"), ({"elite": 5, "population": 5}, "elite"),
])
def test_ga_config_validates(kwargs, match):
    with pytest.raises(ValueError, match=match):
        GAConfig(**kwargs)


def test_ga_rejects_bad_fitness():
    with pytest.raises(ValueError, match="fitness"):
        _ga().tell(np.full(100, np.nan))


# ------------------------------------------------------------------ FRL
def test_frl_learner_updates_actor_and_critic():
    agent_type = get_agent_type("frl-b")
    rng = np.random.default_rng(0)
    learner = FRLLearner(initial_actor(agent_type, rng), initial_critic(agent_type, rng),
                         StochasticActionModifier(np.random.default_rng(1)), 0.05)
    start = learner.actor.genome().copy()
    q0 = learner.critic.q.copy()
    x = np.array([0.2, -0.1])
    for k in range(30):
        learner.act(x)
        x_next = np.array([0.2 + 0.02 * np.sin(k), -0.1])
        learner.learn(-1.0 if k % 3 == 0 else 0.0, x_next, failed=False)
        x = x_next
    assert not np.array_equal(learner.actor.genome(), start)
    assert not np.array_equal(learner.critic.q, q0)


# ------------------------------------------------------------------ agent types
def test_agent_types_match_the_paper_tables():
    assert set(AGENT_TYPES) == {"garl", "gafrl-a", "gafrl-b", "gafrl-c", "frl-nn", "frl-a",
                                "frl-b", "frl-c", "cmaes-fuzzy", "ga-linear"}
    t = AGENT_TYPES
    c, cm = t["gafrl-c"], t["cmaes-fuzzy"]  # the baseline differs from gafrl-c in search only
    assert (cm.actor, cm.critic, cm.feedback, cm.learning) == \
        (c.actor, c.critic, c.feedback, c.learning)
    lin = t["ga-linear"]  # the other baseline differs from gafrl-c in its actor only
    assert (lin.actor, lin.critic, lin.feedback, lin.learning, lin.search) == \
        ("linear", c.critic, c.feedback, c.learning, c.search)
    assert (c.search, cm.search) == ("ga", "cmaes")
    assert (t["garl"].actor, t["garl"].critic, t["garl"].feedback) == ("nn", "nn", "crisp")
    assert (t["gafrl-a"].actor, t["gafrl-a"].critic) == ("fuzzy", "nn")
    assert (t["gafrl-b"].critic, t["gafrl-b"].feedback) == ("fuzzy", "crisp")
    assert (t["gafrl-c"].critic, t["gafrl-c"].feedback) == ("fuzzy", "fuzzy")
    assert all(t[n].learning == "frl" for n in ("frl-nn", "frl-a", "frl-b", "frl-c"))
    with pytest.raises(ValueError, match="gafrl-a"):
        get_agent_type("gafrl-z")


def test_initial_populations():
    rng = np.random.default_rng(0)
    ga = initial_search(get_agent_type("gafrl-a"), GAConfig(population=10), rng)
    assert np.array_equal(ga.population[0], expert_genome())
    assert np.abs(ga.population - expert_genome()).max() < 1.0
    garl = initial_search(get_agent_type("garl"), GAConfig(population=10), rng)
    assert garl.population.shape == (10, 21) and garl.population.std() > 0.3
    fuzzy_b = initial_critic(get_agent_type("gafrl-b"), rng)
    fuzzy_c = initial_critic(get_agent_type("gafrl-c"), rng)
    assert fuzzy_b.q.max() == 0.0 and fuzzy_c.q.max() > 0


@pytest.mark.slow
def test_learners_import_neither_pybullet_nor_ray():
    code = ("import sys, agents.agent_types, agents.frl, agents.critics, agents.ga; "
            "print('pybullet' in sys.modules, 'ray' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "False"]


# ----------------------------------------------------------------- CMA-ES baseline
def _ellipsoid(x):
    x = np.atleast_2d(x)
    return np.sum(10.0 ** (3 * np.arange(x.shape[1]) / (x.shape[1] - 1)) * x ** 2, axis=1)


def _evaluations_to(target, make_es, tell, ask, limit=40000):
    evaluations = 0
    while evaluations < limit:
        pop = ask(make_es)
        values = _ellipsoid(pop)
        evaluations += len(values)
        if values.min() < target:
            return evaluations
        tell(make_es, pop, values)
    return limit


def test_jacobi_eigen_diagonalises_a_symmetric_matrix():
    from biped_marl.agents.cmaes import jacobi_eigen
    a = np.random.default_rng(0).normal(size=(17, 17))
    spd = a @ a.T + 0.1 * np.eye(17)
    values, vectors = jacobi_eigen(spd.tolist())
    b = np.array(vectors)
    assert np.allclose(b.T @ b, np.eye(17), atol=1e-12)
    assert np.allclose(b @ np.diag(values) @ b.T, spd, rtol=1e-10, atol=1e-10)
    assert np.allclose(sorted(values), np.linalg.eigvalsh(spd), rtol=1e-10)


def test_cmaes_converges_on_the_ellipsoid_as_fast_as_pycma():
    """Cross-check against pycma (positive weights, same λ, σ0 and start), 10-D ellipsoid
    to 1e-8: the evaluations needed, median of three seeds, within 1.5x of pycma's."""
    cma = pytest.importorskip("cma")
    from biped_marl.agents.cmaes import CMAES
    ours, theirs = [], []
    for seed in range(3):
        es = CMAES(np.full(10, 3.0), 2.0, np.ones(10), 10, np.random.default_rng(seed))
        ours.append(_evaluations_to(1e-8, es, lambda e, p, v: e.tell(-v), lambda e: e.ask()))
        ref = cma.CMAEvolutionStrategy(np.full(10, 3.0), 2.0, {
            "popsize": 10, "CMA_active": False, "seed": seed + 1, "verbose": -9})
        box = {}

        def ask(e, box=box):
            box["x"] = e.ask()
            return np.array(box["x"])

        theirs.append(_evaluations_to(1e-8, ref, lambda e, p, v, box=box: e.tell(box["x"], list(v)),
                                      ask))
    assert max(ours) < 40000 and max(theirs) < 40000
    assert np.median(ours) <= 1.5 * np.median(theirs)


def test_cmaes_is_seeded_resumable_and_leaves_the_global_rng_alone():
    import json

    from biped_marl.agents.cmaes import CMAES
    from biped_marl.workers.training.run_folder import from_data, to_data
    np.random.seed(123)
    global_state = np.random.get_state()[1].copy()

    def run(es, generations):
        for _ in range(generations):
            es.tell(-_ellipsoid(es.ask()))
        return es

    scale = np.r_[np.full(10, 0.1), np.ones(7)]
    straight = run(CMAES(np.ones(17), 1.0, scale, 20, np.random.default_rng(7)), 6)
    half = run(CMAES(np.ones(17), 1.0, scale, 20, np.random.default_rng(7)), 3)
    data = from_data(json.loads(json.dumps(to_data(half.to_dict()))))  # as a checkpoint does
    resumed = run(CMAES.from_dict(data), 3)
    assert resumed.ask().tobytes() == straight.ask().tobytes()
    assert np.array_equal(np.random.get_state()[1], global_state)
    first = CMAES(np.ones(17), 1.0, scale, 20, np.random.default_rng(7)).ask()
    assert np.array_equal(first[0], np.ones(17))  # the start is walked
    with pytest.raises(ValueError, match="fitness must be 20 finite values"):
        straight.tell(np.full(19, 1.0))
    with pytest.raises(ValueError, match="sigma"):
        CMAES(np.ones(17), 0.0, scale, 20, np.random.default_rng(7))


# ----------------------------------------------------------------- Table 5 statistics
def test_rank_test_is_the_exact_one_sided_mann_whitney():
    import math

    from biped_marl.workers.reporting.table5 import rank_test
    assert rank_test([1, 2], [3, 4]) == pytest.approx(1 / 6)  # 1 of C(4, 2) splits
    assert rank_test([3, 4], [1, 2]) == 1.0
    assert rank_test([1.0, math.inf], [math.inf, math.inf]) == pytest.approx(0.5)  # ties share
    with pytest.raises(ValueError, match="at least one run"):
        rank_test([], [1.0])


def test_table5_rows_pool_held_out_and_count_runs_that_never_succeeded():
    from biped_marl.workers.reporting.reproduce import parse_seeds
    from biped_marl.workers.reporting.table5 import RunRecord, ordering_tests, reading, table5_rows

    def record(agent, seed, iterations, sim, held):
        return RunRecord(agent, "paper", seed, iterations, sim, held, 10, 1000.0,
                         {"expert": seed + 1, "linear": 9})
    records = [record("gafrl-c", 0, 3, 300.0, 9), record("gafrl-c", 1, None, None, 5),
               record("gafrl-c", 2, 5, 500.0, 8), record("gafrl-b", 0, 9, 900.0, 2)]
    rows = {r["agent"]: r for r in table5_rows(records)}
    assert rows["gafrl-c"]["iterations_to_success"] == "4 [3–5]"
    assert rows["gafrl-c"]["never_succeeded"] == 1
    assert rows["gafrl-c"]["held_out"] == "22/30"
    assert rows["gafrl-c"]["held_out_per_seed"] == "9/10 5/10 8/10"
    assert rows["gafrl-b"]["sim_seconds_to_success"] == "900 [900–900]"
    assert rows["gafrl-c"]["expert_held_out"] == "6/30"  # 1 + 2 + 3 on the same seeds
    assert rows["gafrl-c"]["linear_held_out"] == "27/30"
    tests = ordering_tests(records, "paper")
    assert [t["claim"] for t in tests] == ["gafrl-c faster than gafrl-b"]
    text = reading(list(rows.values()), tests)
    assert "gafrl-c 4 [3–5] (33)" in text and "gafrl-c 22/30 (expert 6/30, linear 27/30)" in text
    assert "of the paper's 1 adjacent pairs, 0 supported" in text  # 3 runs against 1: p = 0.5
    # a run without a reference's walks leaves the pooled cell empty instead of undercounting
    partial = records + [RunRecord("gafrl-b", "paper", 1, 2, 200.0, 3, 10, 1000.0)]
    assert {r["agent"]: r for r in table5_rows(partial)}["gafrl-b"]["expert_held_out"] is None
    assert parse_seeds("0-2,5") == [0, 1, 2, 5]
    with pytest.raises(ValueError, match="run seeds"):
        parse_seeds("2-1")


def test_the_reproduction_plan_runs_either_half_or_both():
    from biped_marl.workers.reporting.reproduce import ReproduceArgs, plan

    def halves(protocols):
        return {(c.protocol, c.agent_spec.learning) for c in plan(
            ReproduceArgs(protocols=protocols, run_seeds="0", robust_run_seeds="0",
                          baseline_run_seeds="0"))}
    assert {p for p, _ in halves("paper")} == {"paper"}
    assert ("paper", "frl") in halves("paper")
    assert {p for p, _ in halves("robust")} == {"robust"}
    assert halves("paper,robust") == halves("paper") | halves("robust")
    with pytest.raises(ValueError, match="protocols must be"):
        plan(ReproduceArgs(protocols="strict"))
    robust = [(c.agent_type, c.seed) for c in plan(ReproduceArgs(protocols="robust"))]
    assert robust[:15] == [(a, s) for s in range(5) for a in ("gafrl-a", "gafrl-b", "gafrl-c")]
    assert robust[15:] == [(a, s) for s in range(3) for a in ("garl", "cmaes-fuzzy",
                                                              "ga-linear")]


def test_the_paired_exact_mcnemar_test():
    from biped_marl.workers.evaluation.statistics import mcnemar_exact
    assert mcnemar_exact(6, 3) == pytest.approx(2 * (1 + 9 + 36 + 84) / 2 ** 9)
    assert mcnemar_exact(3, 6) == mcnemar_exact(6, 3)
    assert mcnemar_exact(0, 6) == pytest.approx(2 / 2 ** 6)
    assert mcnemar_exact(0, 0) == 1.0 and mcnemar_exact(4, 4) == 1.0
    with pytest.raises(ValueError, match="discordant"):
        mcnemar_exact(-1, 2)
    from biped_marl.workers.evaluation.statistics import discordant
    assert discordant([True, True, False, False], [True, False, True, False]) == (1, 1)
    assert discordant([True, True, True], [False, False, True]) == (2, 0)
    with pytest.raises(ValueError, match="same seeds"):
        discordant([True], [True, False])


def test_spearman_rho_ranks_ties_by_their_average():
    from biped_marl.workers.evaluation.statistics import average_ranks, spearman_rho
    assert list(average_ranks([3.0, 1.0, 3.0, 2.0])) == [3.5, 1.0, 3.5, 2.0]
    assert spearman_rho([1, 2, 3, 4], [10, 20, 30, 1000]) == pytest.approx(1.0)
    assert spearman_rho([1, 2, 3, 4], [4, 3, 2, 1]) == pytest.approx(-1.0)
    # Pearson on the average ranks [1, 2.5, 2.5, 4] and [1, 2, 3, 4]: 4.5 / sqrt(4.5 * 5).
    assert spearman_rho([1, 2, 2, 3], [1, 2, 3, 4]) == pytest.approx(4.5 / np.sqrt(4.5 * 5))
    assert np.isnan(spearman_rho([1, 1, 1], [1, 2, 3])) and np.isnan(spearman_rho([1, 2], [2, 1]))
    with pytest.raises(ValueError, match="paired"):
        spearman_rho([1, 2, 3], [1, 2])


def test_percentile_censored_is_numpys_where_defined_and_inf_off_the_grid():
    from biped_marl.workers.evaluation.statistics import percentile_censored
    finite = [3.0, 1.0, 2.0, 5.0]
    for q in (0.0, 2.5, 50.0, 97.5, 100.0):
        assert percentile_censored(finite, q) == float(np.percentile(finite, q))
    censored = [4.5] * 30 + [math.inf] * 10  # a J50 beyond the grid in a quarter of draws
    assert percentile_censored(censored, 2.5) == 4.5
    assert percentile_censored(censored, 97.5) == math.inf  # numpy: nan
    with np.errstate(invalid="ignore"):
        assert math.isnan(float(np.percentile(censored, 97.5)))
    assert percentile_censored([1.0, math.inf], 0.0) == 1.0
    with pytest.raises(ValueError, match="percentile"):
        percentile_censored(finite, 101.0)
    with pytest.raises(ValueError, match="NaN"):
        percentile_censored([1.0, math.nan], 50.0)
