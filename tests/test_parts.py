"""worlds.parts: scene pieces built with PyMJCF, compiled by real MuJoCo and rendered offscreen."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from worlds import arm_camera, mural, parts, reach
from worlds.render import OffscreenCamera

SCENES = {"mural": mural.scene, "reach": reach.scene, "arm_camera": arm_camera.scene}


def name_id(model, kind: str, name: str) -> int:
    index = mujoco.mj_name2id(model, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), name)
    assert index >= 0, f"no {kind} {name!r}"
    return index


def wall_scene(**wall):
    """A head looking at a wall, lit, for rendering tests."""
    root = parts.scene("test", headlight=None, offscreen=64)
    parts.light(root, pos=(0, 0, 3), direction=(1, 0, 0), diffuse=0.8, ambient=0.2, specular=0)
    parts.pan_tilt_head(root, fovy=30)
    return root


@pytest.mark.parametrize("name", sorted(SCENES))
def test_world_scenes_compile_with_the_fast_rendering_settings(name):
    model = parts.compile_model(SCENES[name]())
    assert model.vis.quality.shadowsize == 0 and model.vis.quality.offsamples == 0
    assert model.nlight >= 1 and not model.light_castshadow.any()
    # Every part's geom is visual only.
    assert not model.geom_contype.any() and not model.geom_conaffinity.any()


def test_pan_tilt_head_names_gains_and_settling():
    root = parts.scene("head", offscreen=32)
    head = parts.pan_tilt_head(root, fovy=10, frequency=100.0, link_inertia=2e-3)
    assert (head.pan.name, head.tilt.name, head.camera.name) == ("pan", "tilt", "eye")
    model = parts.compile_model(root)
    data = mujoco.MjData(model)
    pan, tilt = name_id(model, "actuator", "pan"), name_id(model, "actuator", "tilt")
    # Critically damped at 100 rad/s: kp = I w^2, kv = 2 I w, pan turning both links.
    assert model.actuator_gainprm[pan, 0] == pytest.approx(4e-3 * 100**2)
    assert model.actuator_biasprm[pan, 2] == pytest.approx(-2 * 4e-3 * 100)
    assert model.actuator_gainprm[tilt, 0] == pytest.approx(2e-3 * 100**2)
    data.ctrl[:] = [0.1, -0.05]
    mujoco.mj_step(model, data, nstep=int(0.2 / model.opt.timestep))
    np.testing.assert_allclose(data.qpos, [0.1, -0.05], atol=1e-6)
    # Positive pan looks right (-y), positive tilt up (+z): the camera's optical axis is its -z.
    axis = -data.cam_xmat[name_id(model, "camera", "eye")].reshape(3, 3)[:, 2]
    assert axis[1] < 0 and axis[2] < 0  # tilt -0.05 looks down


def test_planar_arm_geometry_and_eye():
    root = parts.scene("arm", gravity=False, contact=False)
    arm = parts.planar_arm(
        root,
        height=0.3,
        lengths=(0.1, 0.2),
        shoulder_range=(-1, 1),
        elbow_range=(-2, 2),
        eye_fovy=50,
    )
    assert arm.eye is not None and arm.fingertip.name == "fingertip"
    model = parts.compile_model(root)
    data = mujoco.MjData(model)
    data.qpos[:] = [math.pi / 2, 0.0]
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(
        data.site_xpos[name_id(model, "site", "fingertip")], [0, 0.3, 0.3], atol=1e-12
    )
    eye = name_id(model, "camera", "eye")
    np.testing.assert_allclose(
        -data.cam_xmat[eye].reshape(3, 3)[:, 2], [0, 1, 0], atol=1e-12
    )  # along the forearm
    np.testing.assert_allclose(model.jnt_range, [[-1, 1], [-2, 2]])
    np.testing.assert_allclose(model.actuator_ctrlrange, [[-1, 1], [-2, 2]])
    assert model.cam_fovy[eye] == 50


@pytest.mark.parametrize("thickness", [0.0, 0.1])
def test_textured_wall_face_is_where_asked_and_renders_its_texture(thickness):
    root = wall_scene()
    checker = parts.material(
        root, "wall", checker=((1, 1, 1), (0, 0, 0)), texrepeat=(4, 4), matte=True
    )
    parts.textured_wall(
        root, distance=2.0, width=4.0, height=3.0, material=checker, thickness=thickness
    )
    model = parts.compile_model(root)
    wall = name_id(model, "geom", "wall")
    face = model.geom_pos[wall, 0] - (model.geom_size[wall, 0] if thickness else 0.0)
    assert face == pytest.approx(2.0)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with OffscreenCamera(model, data, "eye", 64, 64) as camera:
        frame = camera.frame()
    # The wall fills the view with its checker: both dark and light squares are visible.
    assert frame.min() < 40 and frame.max() > 150


def test_material_from_a_png_file(tmp_path):
    import cv2

    path = tmp_path / "grey.png"
    cv2.imwrite(str(path), np.full((8, 8, 3), 100, np.uint8))
    root = wall_scene()
    parts.textured_wall(
        root,
        distance=2.0,
        width=4.0,
        height=3.0,
        material=parts.material(root, "wall", file=path, matte=True),
    )
    model = parts.compile_model(root)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with OffscreenCamera(model, data, "eye", 32, 32) as camera:
        frame = camera.frame().astype(int)
    assert model.ntex == 1 and frame.std() < 2, "a flat grey texture renders flat"


def test_target_marker_moves_with_its_mocap_position():
    root = parts.scene("marker")
    body = parts.target_marker(
        root, pos=(1, 0, 0), type="cylinder", size=(0.05, 0.01), rgba=(1, 0, 0, 1), geom="disc"
    )
    assert body.name == "target"
    model = parts.compile_model(root)
    data = mujoco.MjData(model)
    target = name_id(model, "body", "target")
    assert model.geom_size[name_id(model, "geom", "disc"), 0] == 0.05
    data.mocap_pos[model.body_mocapid[target]] = (0.5, 0.2, 0.1)
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(data.xpos[target], (0.5, 0.2, 0.1))


def test_to_xml_is_clean_and_export_round_trips(tmp_path):
    root = mural.scene()
    text = parts.to_xml(root)
    assert "//unnamed" not in text and 'class="/"' not in text
    path = parts.export(root, tmp_path / "out", "scene.xml")
    assert path == tmp_path / "out" / "scene.xml"
    assert [p.suffix for p in sorted(path.parent.iterdir())] == [".png", ".xml"]
    assert 'kp="80"' in path.read_text(), "exported numbers are short"
    exported, built = mujoco.MjModel.from_xml_path(str(path)), parts.compile_model(root)
    for field in (
        "geom_pos",
        "geom_size",
        "body_pos",
        "cam_fovy",
        "jnt_range",
        "actuator_gainprm",
        "tex_data",
    ):
        np.testing.assert_allclose(
            getattr(exported, field), getattr(built, field), rtol=1e-11, err_msg=field
        )
    assert parts.compile_model(path).ngeom == built.ngeom
    spec = parts.to_spec(root)
    assert spec.camera("eye") is not None and spec.texture("mural") is not None


# Bad input ------------------------------------------------------------------------------------------


def test_bad_part_arguments_are_refused_with_what_was_expected(tmp_path):
    with pytest.raises(ValueError, match=r"timestep must be > 0 seconds, got 0"):
        parts.scene("x", timestep=0)
    root = parts.scene("x")
    with pytest.raises(ValueError, match=r"material 'm': give a checker or a file, not both"):
        parts.material(root, "m", checker=((1, 1, 1), (0, 0, 0)), file=tmp_path / "a.png")
    with pytest.raises(ValueError, match=r"texture file '.*missing.png' does not exist"):
        parts.material(root, "m", file=tmp_path / "missing.png")
    with pytest.raises(ValueError, match=r"textured_wall 'wall': need distance, width, height > 0"):
        parts.textured_wall(
            root,
            distance=1.0,
            width=-1.0,
            height=1.0,
            material=parts.material(root, "w", rgba=(1, 1, 1, 1)),
        )
    with pytest.raises(ValueError, match=r"must end with .xml, got 'scene.txt'"):
        parts.export(root, tmp_path, "scene.txt")


def test_compile_errors_name_the_scene_or_file(tmp_path):
    with pytest.raises(ValueError, match=r"MJCF file '.*nowhere.xml': no such file"):
        parts.compile_model(tmp_path / "nowhere.xml")
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><geom type='bx'/></worldbody></mujoco>")
    with pytest.raises(ValueError, match=r"broken.xml' does not compile: .*bx"):
        parts.compile_model(broken)
    root = parts.scene("bad")
    root.worldbody.add("body", name="massless").add("joint", type="free")
    with pytest.raises(ValueError, match=r"scene 'bad' does not compile: .*mass"):
        parts.compile_model(root)


@pytest.mark.slow
def test_eye_turns_a_camera_into_a_pixel_observation():
    from worlds.encoders import pixelize

    root = wall_scene()
    checker = parts.material(
        root, "wall", checker=((1, 1, 1), (0, 0, 0)), texrepeat=(2, 2), matte=True
    )
    parts.textured_wall(root, distance=2.0, width=4.0, height=3.0, material=checker)
    model = parts.compile_model(root)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    eye = parts.Eye(model, data, "eye", 40, 4)
    try:
        observation = eye.look()
        assert observation.shape == (32,) and eye.frame.shape == (40, 40, 3)
        np.testing.assert_array_equal(eye.pixels, pixelize(eye.frame, 4))
        np.testing.assert_allclose(
            observation, np.concatenate([eye.pixels.ravel(), 1 - eye.pixels.ravel()])
        )
        assert eye.pixels.std() > 0.1, "the checker shows in the view"
    finally:
        eye.close()
    eye.close()
    assert eye.closed
