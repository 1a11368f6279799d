"""`make test-fast` (``pytest -m "not slow"``) leaves out the modules that simulate, stream or run the demo
and the examples, and the heaviest property sweeps and subprocess checks of the other modules (several
seconds each); the rest of the suite is the inner loop. Tests may also carry ``@pytest.mark.slow``."""

from __future__ import annotations

import pytest

#: whole modules of MuJoCo runs (one by one, batched, on a local Ray), emulated streams in real time, the demo,
#: the examples and the site
SLOW_MODULES = {"test_demo.py", "test_sim.py", "test_wrist_models.py", "test_drivers.py", "test_cli_edges.py",
                "test_stream_proper_euler.py", "test_examples.py", "test_verify_many.py", "test_verify_ray.py"}


#: single tests (by function name) of the other modules
SLOW_TESTS = {
    "test_property_third_derivative", "test_property_third_derivative_near_antipodal",
    "test_limits_hold_on_samples_sweep", "test_every_double_reads_back_bit_for_bit",
    "test_fuzz_plan_geometry", "test_fuzz_parse_waypoints_only_input_errors", "test_fuzz_geometry_points",
    "test_the_valid_documents_are_valid", "test_planning_loads_no_outer_layer", "test_plan_works_without_any_extra",
    "test_a_command_without_its_extra_exits_2_with_one_line", "test_paper_prints_table1_and_c2_failure",
    "test_end_jets_match_the_differentiated_recursion", "test_a_process_pinned_to_one_core_uses_one_thread",
    "test_fk_ik_round_trip_is_exact", "test_rough_walk_follows_its_c4_curve", "test_rough_walks_smoother_than_rotation_spline",
    "test_reported_ratio_matches_the_planned_duration", "test_ik_reaches_every_orientation_even_at_the_singularity",
    "test_random_walk_10k_planned", "test_random_walk_10k_timed", "test_property_random_spheres",
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.name in SLOW_MODULES or item.originalname in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)
