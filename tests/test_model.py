"""The shipped Panda model: kinematics, inertias, limits, payloads, generated files."""

import numpy as np
import pytest
import yaml
from pydrake.multibody.plant import MultibodyPlant

from erg_drake.model.body import paper_body
from erg_drake.model.robot import (
    FLANGE_FRAME, add_panda, make_panda_plant, model_parameters, panda_limits,
    payload_names)
from erg_drake.resources import models_dir


def test_flange_at_zero_configuration():
    plant = make_panda_plant()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.zeros(7))
    p = plant.GetFrameByName(FLANGE_FRAME).CalcPoseInWorld(context).translation()
    np.testing.assert_allclose(p, [0.088, 0.0, 0.926], atol=1e-9)


def test_dh_table_gives_the_same_flange_pose_at_random_configurations(rng):
    """Craig (modified) DH of the data file vs. the URDF joint origins."""
    dh = model_parameters()["dh"]
    plant = make_panda_plant()
    context = plant.CreateDefaultContext()
    for _ in range(5):
        q = rng.uniform(-2, 2, 7)
        T = np.eye(4)
        for (a, d, alpha), theta in zip(dh, list(q) + [0.0]):
            ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
            T = T @ np.array([[ct, -st, 0, a], [st * ca, ct * ca, -sa, -d * sa],
                              [st * sa, ct * sa, ca, d * ca], [0, 0, 0, 1]])
        plant.SetPositions(context, q)
        X = plant.GetFrameByName(FLANGE_FRAME).CalcPoseInWorld(context)
        np.testing.assert_allclose(X.GetAsMatrix4(), T, atol=1e-9)


def test_arm_mass_matches_identified_set():
    plant = make_panda_plant()
    context = plant.CreateDefaultContext()
    # Gaz et al. 2019 feasible set, links 0..7 (sum of the published masses).
    assert plant.CalcTotalMass(context) == pytest.approx(16.691901, abs=1e-9)


def test_link_inertias_are_the_published_ones():
    plant = make_panda_plant()
    context = plant.CreateDefaultContext()
    links = model_parameters()["links"]
    for i in range(8):
        body = plant.GetBodyByName(f"panda_link{i}")
        M = body.CalcSpatialInertiaInBodyFrame(context)
        published = links[f"link{i}"]
        assert M.get_mass() == pytest.approx(published["mass"])
        np.testing.assert_allclose(M.get_com(), published["com"], atol=1e-12)
        I = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
        inertia = published["inertia"]
        np.testing.assert_allclose(np.diag(I), [inertia["ixx"], inertia["iyy"], inertia["izz"]],
                                   atol=1e-12)
        assert I[0, 1] == pytest.approx(inertia["ixy"], abs=1e-12)


def test_limits_from_model_and_data_file(limits):
    # Franka's published figures (Merckaert et al. §V-A, Joseph et al. table I).
    np.testing.assert_allclose(limits.tau_max, [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_allclose(limits.q_min, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    np.testing.assert_allclose(limits.q_max, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
    np.testing.assert_allclose(limits.qd_max, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_allclose(limits.qdd_max, [15, 7.5, 10, 12.5, 15, 20, 20])
    np.testing.assert_allclose(limits.qddd_max, [7500, 3750, 5000, 6250, 7500, 10000, 10000])
    assert (limits.ee_linear_speed, limits.ee_angular_speed) == (1.7, 2.5)
    assert make_panda_plant().num_actuators() == 7


def test_simulated_plant_can_drop_position_limits():
    plant = MultibodyPlant(0.001)
    add_panda(plant, position_limits=False)
    plant.Finalize()
    assert np.all(np.isinf(plant.GetPositionLowerLimits()))
    assert np.all(np.isinf(plant.GetPositionUpperLimits()))


@pytest.mark.parametrize("payload, mass", [("flange_mass_2p5kg", 2.5), ("franka_hand_0p7kg", 0.73)])
def test_payload_variants(payload, mass):
    plant = make_panda_plant(payload=payload)
    assert plant.CalcTotalMass(plant.CreateDefaultContext()) == pytest.approx(16.691901 + mass)


def test_payload_mass_override_scales_inertia():
    nominal = make_panda_plant(payload="flange_mass_2p5kg")
    heavier = make_panda_plant(payload="flange_mass_2p5kg", payload_kg=5.0)
    i_nom = nominal.GetBodyByName("flange_mass_2p5kg").default_rotational_inertia()
    i_big = heavier.GetBodyByName("flange_mass_2p5kg").default_rotational_inertia()
    np.testing.assert_allclose(i_big.CopyToFullMatrix3(), 2 * i_nom.CopyToFullMatrix3())
    assert "none" in payload_names()
    with pytest.raises(ValueError, match="unknown payload"):
        make_panda_plant(payload="anvil")


def test_paper_body_is_the_chain_of_joint_origins():
    body = paper_body()
    plant = make_panda_plant()
    for frame in body.point_frames:
        plant.GetFrameByName(frame)  # exists
    assert body.num_capsules == len(body.point_frames) - 1 == 7
    np.testing.assert_array_equal(body.capsule_b - body.capsule_a, 1)
    assert np.all(body.radii > 0) and np.all(body.point_offsets == 0)
    np.testing.assert_array_equal(paper_body([0.0] * 7).radii, np.zeros(7))
    with pytest.raises(ValueError, match="radii"):
        paper_body([0.1] * 3)


def test_committed_model_files_are_the_generator_output():
    import importlib.util

    spec = importlib.util.spec_from_file_location("gen", models_dir() / "generate_panda_urdf.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    for path, text in gen.generated_files().items():
        assert path.read_text() == text, f"{path.name} is stale: run models/generate_panda_urdf.py"


def test_urdf_limits_equal_the_data_file():
    data = yaml.safe_load((models_dir() / "panda_parameters.yaml").read_text())["limits"]
    limits = panda_limits(make_panda_plant())
    np.testing.assert_array_equal(limits.q_min, data["q_min"])
    np.testing.assert_array_equal(limits.tau_max, data["tau_max"])


def test_a_mismatched_plant_carries_the_tool_and_the_scaled_links():
    """PlantMismatch (the simulated plant only): a point mass at the flange-frame point adds
    m·J_pᵀ·g to the gravity torques (J_p from Drake on the model, without the tool), and
    the link factors scale the links' masses (Drake's total mass)."""
    from pydrake.multibody.tree import JacobianWrtVariable

    from erg_drake.model.robot import PlantMismatch

    payload, at = "franka_hand_0p7kg", np.array([0.02, -0.01, 0.1])
    model = make_panda_plant(payload=payload)
    tool = make_panda_plant(payload=payload, mismatch=PlantMismatch(tool_kg=0.8, tool_at=tuple(at)))
    scales = (1.05, 0.95, 1.1, 1.0, 0.9, 1.02, 1.0)
    links = make_panda_plant(payload=payload, mismatch=PlantMismatch(link_mass_scale=scales))
    q = np.array([0.3, 0.6, -0.2, -1.9, 0.1, 2.5, 0.785])
    contexts = []
    for plant in (model, tool, links):
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, q)
        contexts.append(context)
    J = model.CalcJacobianTranslationalVelocity(
        contexts[0], JacobianWrtVariable.kV, model.GetFrameByName("panda_link8"), at,
        model.world_frame(), model.world_frame())
    expected = model.CalcGravityGeneralizedForces(contexts[0]) + 0.8 * J.T @ model.gravity_field().gravity_vector()
    np.testing.assert_allclose(tool.CalcGravityGeneralizedForces(contexts[1]), expected, atol=1e-9)
    masses = [model.GetBodyByName(f"panda_link{k}").default_mass() for k in range(1, 8)]
    np.testing.assert_allclose(
        links.CalcTotalMass(contexts[2]) - model.CalcTotalMass(contexts[0]),
        sum((s - 1) * m for s, m in zip(scales, masses)), rtol=1e-9)
    scaled = links.GetBodyByName("panda_link3").default_rotational_inertia().get_moments()
    np.testing.assert_allclose(
        scaled, 1.1 * model.GetBodyByName("panda_link3").default_rotational_inertia().get_moments(),
        rtol=1e-9)
