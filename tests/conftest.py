"""Test tiers: ``unit`` (library functions, fast) and ``e2e`` (end-to-end runs).

End-to-end tests run a study, the ``ocp`` command or a sweep in subprocesses or worker
pools; they are marked ``e2e`` here by module (``E2E_MODULES``) or one by one with
``@pytest.mark.e2e``. Every other test is marked ``unit``. ``make test-unit`` runs
``-m unit``, ``make test-e2e`` runs ``-m e2e``, ``make test`` runs both.
"""

import pytest

#: Test modules that are end-to-end as a whole (studies, the command line, the README).
E2E_MODULES = {
    "test_cli", "test_readme", "test_study_free_vs_optimal", "test_study_human_strike",
    "test_study_paper_forward", "test_study_sweeps", "test_sweep_stages",
}

#: Single end-to-end tests in otherwise unit modules (worker processes, Dask clusters, signals
#: sent to subprocesses), by ``module::test`` name (parametrised ids included).
E2E_TESTS = {
    "test_sweep::test_local_workers_give_the_same_table",
    "test_sweep::test_dask_local_cluster_gives_the_same_table",
    "test_sweep::test_resume_after_sigkill_computes_only_the_missing_points",
    "test_sweep::test_dask_worker_killed_mid_sweep_the_sweep_finishes",
    "test_sweep::test_local_workers_exit_when_the_sweep_process_is_killed",
    "test_sweep::test_a_stopped_sweep_command_exits_with_its_status_and_one_line",
    "test_sweep::test_an_unreachable_scheduler_is_one_bounded_error",
    "test_sweep::test_dask_workers_that_cannot_run_the_sweep_are_reported_not_waited_for",
    "test_sweep::test_a_swept_horizon_is_one_column_and_the_sweep_finishes",
    "test_tasks::test_three_segments_with_ranges_of_motion_per_joint",
    "test_actuated_ocp::test_actuated_multistart_with_free_release_in_spawned_workers",
    "test_search::test_family_down_pass_in_the_pool_equals_serial",
    "test_search::test_parallel_pool_equals_serial",
    "test_io_output::test_exit_process_ends_a_process_whose_shutdown_hangs",
    "test_simulate::test_sigterm_handler_exception_surfaces_from_cvodes",
    "test_simulate::test_ctrl_c_raises_keyboard_interrupt",
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        module = item.module.__name__.rsplit(".", 1)[-1] if item.module else ""
        name = f"{module}::{item.originalname or item.name}"
        if (module in E2E_MODULES or name in E2E_TESTS) and "e2e" not in item.keywords:
            item.add_marker(pytest.mark.e2e)
        if "e2e" not in item.keywords:
            item.add_marker(pytest.mark.unit)
