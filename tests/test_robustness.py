"""The robustness study's findings on its own cases (diagrams/sweeps/robustness.yaml).

Payload mismatch breaks the ERG's guarantees in two different ways: a heavier plant than
modelled overshoots the joint range (the static margin δ_q in the DSM absorbs it,
tighter limits do not); a lighter one exceeds the EE angular speed limit (δ does not
help, and on some cases not even 10 % tighter limits). Rolling out both payloads
(erg.payload_hypotheses) removes both without tightening anything. And with old obstacle
data (latency, a frozen stream) a robot reaching toward a moving arm touches it unless the
data age inflates the obstacles and stops the governor (robustness_sensing.yaml); the
braking QP likewise moves while the true separation is 0 (robustness_sensing_braking.yaml).
"""

import pytest

from erg_drake.sweep.cases import Sweep
from erg_drake.sweep.worker import run_case


@pytest.fixture(scope="module")
def cases():
    return Sweep("robustness")


def run(sweep, seed, fault, margins, tightening):
    case = sweep.case_for({"random.seed": seed, "fault": fault, "margins": margins,
                           "erg.dsm_tightening": tightening})
    row = run_case(case.text, case.run_id)
    assert row["status"] == "ok", row["error"]
    return row


def test_heavier_plant_overshoots_the_joint_range_unless_delta_is_in_the_dsm(cases):
    fault = "payload_plant_2p5_model_0p7"
    assert run(cases, 2, "none", "none", 0.0)["enforced_violation_count"] == 0  # the case itself is fine
    bad = run(cases, 2, fault, "none", 0.1)
    assert bad["enforced_violations"] == "joint_range" and bad["joint_range_margin"] < 0
    good = run(cases, 2, fault, "delta_paper", 0.0)
    assert good["enforced_violation_count"] == 0 and good["joint_range_margin"] > 0.09


def test_lighter_plant_exceeds_the_ee_angular_speed_unless_limits_are_tightened(cases):
    fault = "payload_plant_0p7_model_2p5"
    assert run(cases, 0, "none", "none", 0.0)["enforced_violation_count"] == 0
    bad = run(cases, 0, fault, "delta_paper", 0.0)
    assert bad["enforced_violations"] == "ee_angular_speed" and bad["ee_angular_speed_usage"] > 1.05
    good = run(cases, 0, fault, "none", 0.1)
    assert good["enforced_violation_count"] == 0 and good["ee_angular_speed_usage"] < 1.0


def test_lighter_plant_beats_tightened_limits_but_not_the_payload_set(cases):
    fault = "payload_plant_0p7_model_2p5"
    bad = run(cases, 12, fault, "delta_paper", 0.1)
    assert "ee_angular_speed" in bad["enforced_violations"] and bad["ee_angular_speed_usage"] > 1.1
    good = run(cases, 12, fault, "payload_set", 0.0)
    assert good["enforced_violation_count"] == 0 and good["enforced_usage"] <= 1.0
    heavy = run(cases, 2, "payload_plant_2p5_model_0p7", "payload_set", 0.0)
    assert heavy["enforced_violation_count"] == 0 and heavy["joint_range_margin"] > 0


@pytest.mark.parametrize("sensing, speed", [("latency_100ms", 1.2), ("frozen_after_0p2s", 0.6)])
def test_old_obstacle_data_touch_the_arm_unless_aged(sensing, speed):
    # The robot reaches toward where the arm moves (sensing_reach.yaml).
    sweep = Sweep("robustness_sensing")

    def row(aging):
        case = sweep.case_for({"sensing": sensing, "aging": aging, "references[0].t": 0.3,
                               "humans[0].approaches[0].speed": speed, "faults.obstacle_seed": 0})
        result = run_case(case.text, case.run_id)
        assert result["status"] == "ok", result["error"]
        return result

    naive, aged = row("none"), row("inflate_and_hold")
    assert "cylinder" in naive["enforced_violations"] and naive["max_kinetic_energy_in_contact"] > 0.1
    # Aged, the data grow at 2 m/s and, beyond the max age, the governor brakes to rest
    # where it is (it stops 8.8 cm from the frozen arm; holding q_v had swung it back).
    assert aged["enforced_violation_count"] == 0 and aged["cylinder_clearance"] > 0.05


@pytest.mark.slow
def test_braking_qp_moves_at_true_contact_with_a_frozen_stream_unless_aged():
    sweep = Sweep("robustness_sensing_braking")

    def row(aging):
        case = sweep.case_for({"sensing": "frozen_after_2s", "aging": aging,
                               "faults.obstacle_seed": 0})
        result = run_case(case.text, case.run_id)
        assert result["status"] == "ok", result["error"]
        return result

    naive, aged = row("none"), row("inflate_and_hold")
    # Unaged, the QP saw the person stay 1.5 m away while they walked in.
    assert naive["braking_speed_at_contact"] > 1.0 and naive["braking_min_sensed_separation"] > 1.0
    assert naive["braking_min_separation"] == 0.0
    assert aged["braking_speed_at_contact"] < 1e-2 and aged["braking_min_sensed_separation"] == 0.0
