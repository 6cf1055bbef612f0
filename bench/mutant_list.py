"""The planted bugs of bench/mutants.py: what each breaks, its exact edits, the tests that must catch it.

A mutant's edits are (file, original text, replacement[, count]); its
catchers are test functions, "file::name", that must fail with it applied.
tests/test_mutant_targets.py checks in CI that every original text is still
found and every catcher exists.
"""

SWIM = "kernels/swim.cl"
FORCES = "kernels/forces.cl"
CPG = "kernels/cpg.cl"
REF = "animat_cl/swim_reference.py"

# Every mutant: name, what it breaks, edits [(file, original, replacement[, count])], catchers (test
# functions, "file::name", that must fail; the files of the catchers are what runs by default).
MUTANTS = [
    {
        "name": "phase-loop-sign",
        "what": "sign flip in the 4-sender phase-delay loop: R(phi) x_j with -sin for +sin (kernel)",
        "edits": [(CPG, "gu[i] += (m0[i] * u0 - s0[i] * v0)", "gu[i] += (m0[i] * u0 + s0[i] * v0)")],
        "catchers": ["tests/test_evolved_bodies.py::test_phase_delays_float64_match_reference",
                     "tests/test_evolved_bodies.py::test_float32_within_tolerance"],
    },
    {
        "name": "count-remainder-offset",
        "what": "wrong sender offset in the link-count remainder loop (senders j >= 4; the production path)",
        "edits": [(CPG, "global const uchar *restrict a0 = B->mcnt + j * k;",
                   "global const uchar *restrict a0 = B->mcnt + (j & 3) * k;")],
        "catchers": ["tests/test_evolved_bodies.py::test_link_counts_float64_match_reference",
                     "tests/test_evolved_bodies.py::test_float32_within_tolerance"],
    },
    {
        "name": "count-eight-weight",
        "what": "the eighth sender of each eight-sender pass subtracted in the link-count loop",
        "edits": [(CPG, "const real qu = (w4 * u4 + w5 * u5) + (w6 * u6 + w7 * u7);",
                   "const real qu = (w4 * u4 + w5 * u5) + (w6 * u6 - w7 * u7);")],
        "catchers": ["tests/test_evolved_bodies.py::test_link_counts_float64_match_reference"],
    },
    {
        "name": "count-eight-offset",
        "what": "the eighth sender of each eight-sender pass reads the seventh's row of link counts",
        "edits": [(CPG, "*restrict a7 = a6 + k;", "*restrict a7 = a5 + k;")],
        "catchers": ["tests/test_evolved_bodies.py::test_link_counts_float64_match_reference"],
    },
    {
        "name": "count-loop-weight",
        "what": "the fourth sender of each pass subtracted in the link-count loop",
        "edits": [(CPG, "gu[i] += (w0 * u0 + w1 * u1) + (w2 * u2 + w3 * u3);",
                   "gu[i] += (w0 * u0 + w1 * u1) + (w2 * u2 - w3 * u3);")],
        "catchers": ["tests/test_evolved_bodies.py::test_link_counts_float64_match_reference"],
    },
    {
        "name": "phase-remainder-offset",
        "what": "the sine matrix of the wrong sender (k - 1 - j for j) in the phase-delay remainder loop",
        "edits": [(CPG, "*restrict ms = B->msin + j * k;", "*restrict ms = B->msin + (k - 1 - j) * k;")],
        "catchers": ["tests/test_evolved_bodies.py::test_phase_delays_float64_match_reference"],
    },
    {
        "name": "drag-swap",
        "what": "lambda_T and lambda_N swapped (Eqs. 11/12) in kernel AND reference",
        "edits": [(FORCES, "const real ft = -R(DRAG_T) * vt", "const real ft = -R(DRAG_N) * vt"),
                  (FORCES, "const real fn = -R(DRAG_N) * vn", "const real fn = -R(DRAG_T) * vn"),
                  (REF, "ft = -config.swim.drag_t *", "ft = -config.swim.drag_n *"),
                  (REF, "fn = -config.swim.drag_n *", "fn = -config.swim.drag_t *")],
        "catchers": ["tests/test_hand_physics.py::test_reference_drag_by_hand",
                     "tests/test_hand_physics.py::test_reference_drag_of_a_hanging_cell_by_hand",
                     "tests/test_hand_physics.py::test_kernel_drag_by_hand"],
    },
    {
        "name": "hanging-tangent",
        "what": "a hanging cell's tangent along its spring instead of across it, in kernel AND reference",
        "edits": [(FORCES, "const real hx = py[c] - py[p], hy = px[p] - px[c];",
                   "const real hx = px[p] - px[c], hy = py[p] - py[c];"),
                  (REF, "t[hang] = np.column_stack([-spoke[:, 1], spoke[:, 0]])", "t[hang] = spoke")],
        "catchers": ["tests/test_hand_physics.py::test_reference_drag_of_a_hanging_cell_by_hand",
                     "tests/test_hand_physics.py::test_kernel_drag_by_hand"],
    },
    {
        "name": "muscle-sign",
        "what": "the bounded stroke runs the wrong way (1 - y for 1 + y: longest at y = +1), kernel AND reference",
        "edits": [(FORCES, "(L0i < R(REST_N) ? L0i : R(REST_N)) * (R(1) + y[S[i]])",
                   "(L0i < R(REST_N) ? L0i : R(REST_N)) * (R(1) - y[S[i]])"),
                  (REF, "np.minimum(L0, b.rest_normal) * (1.0 + y) / 2.0",
                   "np.minimum(L0, b.rest_normal) * (1.0 - y) / 2.0")],
        "catchers": ["tests/test_physics.py::test_reference_stroke_law_by_hand",
                     "tests/test_physics.py::test_kernel_stroke_law_by_hand"],
    },
    {
        "name": "rk4-weight",
        "what": "wrong RK4 weights (1/6, 1/3, 1/6, 1/3) in the tableau kernel and reference share",
        "edits": [("animat_cl/evaluator.py", '"rk4": ((0.0, 0.5, 0.5, 1.0), (1 / 6, 1 / 3, 1 / 3, 1 / 6), 4)',
                   '"rk4": ((0.0, 0.5, 0.5, 1.0), (1 / 6, 1 / 3, 1 / 6, 1 / 3), 4)')],
        "catchers": ["tests/test_physics.py::test_cpg_convergence_order",
                     "tests/test_physics.py::test_swim_distance_convergence_order"],
    },
    {
        "name": "rk4-weight-kernel",
        "what": "the kernel's last two stage weights swapped (the reference keeps the tableau)",
        "edits": [(SWIM, "const real W[4] = {R(RK_B0), R(RK_B1), R(RK_B2), R(RK_B3)};",
                   "const real W[4] = {R(RK_B0), R(RK_B1), R(RK_B3), R(RK_B2)};")],
        "catchers": ["tests/test_kernel_vs_reference.py::test_float64_distance_matches_reference",
                     "tests/test_evolved_bodies.py::test_link_counts_float64_match_reference"],
    },
    {
        "name": "no-centring",
        "what": "bodies no longer moved to the origin before the swim (float32 loses precision far out)",
        "edits": [("animat_cl/batch.py", "centre /= np.maximum(ix.n, 1)[:, None]", "centre[:] = 0.0")],
        "catchers": ["tests/test_float32.py::test_float32_body_far_from_the_origin"],
    },
    {
        "name": "eq9-distance-scale",
        "what": "Eq. 9 with d - c3 for d - 10 c3",
        "edits": [("animat_cl/morphology.py", "(dist - 10.0 * c[:, 2:3])", "(dist - c[:, 2:3])")],
        "catchers": ["tests/test_hand_physics.py::test_eq9_threshold_by_hand",
                     "tests/test_morphology.py::test_link_frequencies_match_eq9"],
    },
    {
        "name": "eq9-threshold-direction",
        "what": "a link when p > phi instead of p < phi",
        "edits": [("animat_cl/morphology.py", "link = p < phi[i, j]", "link = p > phi[i, j]")],
        "catchers": ["tests/test_hand_physics.py::test_eq9_threshold_by_hand",
                     "tests/test_morphology.py::test_link_frequencies_match_eq9"],
    },
    {
        "name": "ring-start-edge",
        "what": "the ring walk leaves its start cell by the last neighbour instead of the first",
        "edits": [("animat_cl/morphology.py", "e0 = int(first[start])", "e0 = int(first[start] + deg[start] - 1)")],
        "catchers": ["tests/test_ring_walk.py::test_walk_starting_at_a_pinch_cell"],
    },
    {
        "name": "local-rule-smaller-nn",
        "what": "the local spring rule measured against the smaller nearest-neighbour distance of the two cells",
        "edits": [("animat_cl/morphology.py", "length <= b.spring_local * np.maximum(nn[edges[:, 0]], nn[edges[:, 1]])",
                   "length <= b.spring_local * np.minimum(nn[edges[:, 0]], nn[edges[:, 1]])")],
        "catchers": ["tests/test_morphology.py::test_local_rule_keeps_every_spring_of_a_compact_blob"],
    },
    {
        "name": "cpg-cells-get-muscles",
        "what": "outer springs of CPG cells become muscles (the paper keeps them passive)",
        "edits": [("animat_cl/morphology.py", "mus = ~is_cpg[cell]", "mus = np.ones(len(cell), bool)")],
        "catchers": ["tests/test_morphology.py::test_cpg_outside_cells_drive_nothing_and_muscles_pick_the_closest_cpg"],
    },
    {
        "name": "muscle-reach-doubled",
        "what": "muscles driven by a CPG up to twice the reach",
        "edits": [("animat_cl/morphology.py", "ok = dist[q, near] <= reach", "ok = dist[q, near] <= 2 * reach")],
        "catchers": ["tests/test_morphology.py::test_muscles_beyond_reach_are_passive"],
    },
    {
        "name": "neuron-quarter-turn",
        "what": "u drives the muscles on [0, pi/2) of the CPG's orientation instead of [0, pi)",
        "edits": [("animat_cl/morphology.py", "muscle_neuron[spring_id[ok]] = (rel[ok] >= np.pi).astype(np.int64)",
                   "muscle_neuron[spring_id[ok]] = (rel[ok] >= 0.5 * np.pi).astype(np.int64)")],
        "catchers": ["tests/test_morphology.py::test_muscle_neurons_follow_the_cpg_orientation"],
    },
    # the host side of evolution: development, the ES, the fitness table, the guard, the run file
    {
        "name": "eq3-window",
        "what": "TF-RU binding window twice as wide (2 epsilon), Eq. 3",
        "edits": [("animat_cl/grn.py", "gate = (config.grn.epsilon - np.abs(", "gate = (2 * config.grn.epsilon - np.abs(")],
        "catchers": ["tests/test_grn.py::test_gate_exactly_at_epsilon_does_not_bind"],
    },
    {
        "name": "eq4-threshold-sign",
        "what": "b_ij = max(c_i + theta_j, 0) for max(c_i - theta_j, 0), Eq. 4",
        "edits": [("animat_cl/grn.py", "np.maximum(conc[:, :, None] - self.theta[None, None, :], 0.0)",
                   "np.maximum(conc[:, :, None] + self.theta[None, None, :], 0.0)")],
        "catchers": ["tests/test_grn.py::test_threshold_b_is_max_c_minus_theta"],
    },
    {
        "name": "diffusion-rate",
        "what": "the five-point diffusion step with D/2 for D/4",
        "edits": [("animat_cl/grid.py", "return fields + (rates / 4.0)[:, None, None] * lap",
                   "return fields + (rates / 2.0)[:, None, None] * lap")],
        "catchers": ["tests/test_grid.py::test_diffusion_point_source_by_hand"],
    },
    {
        "name": "diffusion-leaky-border",
        "what": "the diffusion's borders absorb (zero outside) instead of zero flux",
        "edits": [("animat_cl/grid.py", "p[:, 0, 1:-1], p[:, -1, 1:-1] = fields[:, 0], fields[:, -1]",
                   "p[:, 0, 1:-1], p[:, -1, 1:-1] = 0.0, 0.0")],
        "catchers": ["tests/test_grid.py::test_diffusion_conserves_mass",
                     "tests/test_grid.py::test_diffusion_zero_flux_corner_by_hand"],
    },
    {
        "name": "deposit-corners",
        "what": "the deposit's second and third corners swapped (amounts land transposed)",
        "edits": [("animat_cl/grid.py", "idx = np.concatenate([base, base + H, base + 1, base + H + 1])",
                   "idx = np.concatenate([base, base + 1, base + H, base + H + 1])")],
        "catchers": ["tests/test_grid.py::test_deposit_off_centre_by_hand",
                     "tests/test_grid.py::test_deposit_is_the_adjoint_of_sample"],
    },
    {
        "name": "batch-box-frozen",
        "what": "develop_many's diffusion box stops growing, so fields never spread past it",
        "edits": [("animat_cl/development_batch.py", "box = (box[0] - 1, box[1] + 1)", "box = (box[0], box[1])")],
        "catchers": ["tests/test_development_batch.py::test_random_genomes_develop_bit_for_bit_as_one_by_one"],
    },
    {
        "name": "sigma-no-floor",
        "what": "the self-adapted step size loses its floor sigma_min",
        "edits": [("animat_cl/genome.py", "max(float(sigma) * float(np.exp(tau * rng.standard_normal())), sigma_min)",
                   "float(sigma) * float(np.exp(tau * rng.standard_normal()))")],
        "catchers": ["tests/test_genome.py::test_mutate_sigma_floor"],
    },
    {
        "name": "tau-one-over-n",
        "what": "the learning rate tau = 1/n for 1/sqrt(n)",
        "edits": [("animat_cl/genome.py", "tau = 1.0 / np.sqrt(max(n_real, 1))", "tau = 1.0 / max(n_real, 1)")],
        "catchers": ["tests/test_genome.py::test_mutate_sigma_self_adaptation_lognormal"],
    },
    {
        "name": "nan-ranks-best",
        "what": "NaN fitness ranked best instead of worst",
        "edits": [("animat_cl/es.py", "key = np.where(np.isnan(fitness), np.inf, fitness)",
                   "key = np.where(np.isnan(fitness), -np.inf, fitness)")],
        "catchers": ["tests/test_es.py::test_rank_puts_nan_last_and_keeps_ties_in_order",
                     "tests/test_es.py::test_nan_offspring_never_beat_finite_ones"],
    },
    {
        "name": "elite-taken-twice",
        "what": "an offspring that is an elitist is also taken again among the best offspring",
        "edits": [("animat_cl/es.py", "for i in rank(offspring.fitness) if int(i) not in taken]",
                   "for i in rank(offspring.fitness)]")],
        "catchers": ["tests/test_es.py::test_offspring_elitist_is_not_taken_twice"],
    },
    {
        "name": "stale-parent-draws",
        "what": "selection ranks the parents by their old draws, ignoring their re-evaluation",
        "edits": [("animat_cl/es.py", "pool = Population.concat(state.parents if parents is None else parents, offspring)",
                   "pool = Population.concat(state.parents, offspring)")],
        "catchers": ["tests/test_es.py::test_reevaluated_parents_are_ranked_by_their_new_draw"],
    },
    {
        "name": "unconnected-not-halved",
        "what": "a body whose CPGs are not all connected keeps its whole distance",
        "edits": [("animat_cl/fitness.py", "return -distance * f.unconnected_factor", "return -distance")],
        "catchers": ["tests/test_fitness.py::test_case_fitness_table"],
    },
    {
        "name": "guard-one-round",
        "what": "the guard checks only the first candidates, not those that move up when they are excluded",
        "edits": [("animat_cl/guard.py", "for _ in range(MAX_ROUNDS):", "for _ in range(1):")],
        "catchers": ["tests/test_guard.py::test_no_unchecked_swimmer_stays_a_candidate"],
    },
    {
        "name": "guard-skips-parents",
        "what": "the guard never checks the re-evaluated parents that would be elitists",
        "edits": [("animat_cl/guard.py", "top = np.r_[rank(fit[:n_offspring])[: config.es.mu], rank(fit)[: config.es.elitists]]",
                   "top = rank(fit[:n_offspring])[: config.es.mu]")],
        "catchers": ["tests/test_guard.py::test_no_unchecked_swimmer_stays_a_candidate"],
    },
    {
        "name": "guard-no-richardson",
        "what": "the guard's error estimate without Richardson's factor 1 / (1 - r^-p)",
        "edits": [("animat_cl/guard.py", "np.abs(coarse - fine) / (1.0 - float(refine) ** -order) / np.abs(fine)",
                   "np.abs(coarse - fine) / np.abs(fine)")],
        "catchers": ["tests/test_guard.py::test_richardson_error_by_hand"],
    },
    {
        "name": "resume-fresh-rng",
        "what": "a resumed run restarts its generator from the seed instead of the checkpoint's state",
        "edits": [("animat_cl/runfile.py", 'rng.bit_generator.state = json.loads(cp.attrs["rng_state"])',
                   "rng = np.random.Generator(np.random.PCG64(seed))")],
        "catchers": ["tests/test_runfile.py::test_resume_is_exact"],
    },
]

# --suite: the tests of the swim, the body and their physics
SUITE = ["tests/test_kernel_vs_reference.py", "tests/test_physics.py", "tests/test_evolved_bodies.py",
         "tests/test_hand_physics.py", "tests/test_float32.py", "tests/test_ring_walk.py",
         "tests/test_morphology.py", "tests/test_device_paths.py", "tests/test_launch_split.py",
         "tests/test_body.py"]
