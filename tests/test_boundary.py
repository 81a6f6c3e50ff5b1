"""Ghost images obey (5.1) and (5.2); corner images and no-slip."""
import numpy as np

from sphstudy.core.ghosts import (CORNER_LID, CORNER_PAPER, TOP, Domain, Ghosts, Particles,
                                  make_ghosts, update_ghosts)

LO, HI = np.zeros(2), np.ones(2)


def ghosts(pos, vel, wall_on, wall_vel, periodic=(False, False), corner=CORNER_PAPER,
           reach=0.2):
    n = len(pos)
    rho = np.linspace(1.0, 1.1, n)
    p = np.linspace(0.0, 0.5, n)
    src, shift, mirror = make_ghosts(pos, n, LO, HI, np.array(periodic), wall_on, reach)
    tot = n + len(src)
    arrs = [np.zeros((tot, 2)), np.zeros((tot, 2)), np.zeros((tot, 2)), np.zeros(tot),
            np.zeros(tot)]
    domain = Domain(LO, HI, np.array(periodic), wall_on, wall_vel, corner)
    update_ghosts(pos, vel, rho, p, n, Ghosts(src, shift, mirror), domain,
                  Particles(*arrs, np.zeros(tot)))
    return src, arrs, rho, p


def test_single_wall_image_5_1():
    pos = np.array([[0.5, 0.95], [0.5, 0.5]])
    vel = np.array([[0.3, -0.2], [0.1, 0.1]])
    wall_on = np.array([False, False, False, True])
    wall_vel = np.zeros((4, 2))
    wall_vel[TOP] = (1.0, 0.0)
    src, (pa, vk, vv, ra, pr), rho, p = ghosts(pos, vel, wall_on, wall_vel)
    assert list(src) == [0]                       # only the particle within reach
    g = 2
    assert np.allclose(pa[g], [0.5, 1.05])        # r' = r + 2d
    assert np.allclose(vv[g], 2 * wall_vel[TOP] - vel[0])   # u' = 2 u_w - u_a
    assert np.allclose(vk[g], [0.3, 0.2])         # kinematic: tangential kept, normal flipped
    assert ra[g] == rho[0] and pr[g] == p[0]


def test_corner_images_5_2_resting_walls_are_no_slip_on_both():
    pos = np.array([[0.05, 0.08]])
    vel = np.array([[0.4, -0.3]])
    wall_on = np.array([True, False, True, False])
    src, (pa, vk, vv, ra, pr), rho, p = ghosts(pos, vel, wall_on, np.zeros((4, 2)))
    assert len(src) == 3
    img = {tuple(np.round(pa[k], 6)): vv[k] for k in range(1, 4)}
    a1 = img[(-0.05, 0.08)]          # across the left wall
    a2 = img[(0.05, -0.08)]          # across the bottom
    a3 = img[(-0.05, -0.08)]         # double image
    assert np.allclose(a1, -vel[0]) and np.allclose(a2, -vel[0]) and np.allclose(a3, vel[0])
    # no slip on the left wall: pairs mirrored across it average to zero
    assert np.allclose(0.5 * (vel[0] + a1), 0) and np.allclose(0.5 * (a2 + a3), 0)
    # and on the bottom wall
    assert np.allclose(0.5 * (vel[0] + a2), 0) and np.allclose(0.5 * (a1 + a3), 0)
    assert np.all(ra[1:] == rho[0]) and np.all(pr[1:] == p[0])


def test_lid_corner_compromise_and_lid_mode():
    pos = np.array([[0.95, 0.93]])
    vel = np.array([[0.2, -0.1]])
    wall_on = np.array([False, True, False, True])
    wall_vel = np.zeros((4, 2))
    wall_vel[TOP] = (1.0, 0.0)
    for corner, expect in ((CORNER_PAPER, vel[0]), (CORNER_LID, vel[0] + [2.0, 0.0])):
        src, (pa, vk, vv, ra, pr), _, _ = ghosts(pos, vel, wall_on, wall_vel, corner=corner)
        img = {tuple(np.round(pa[k], 6)): vv[k] for k in range(1, 4)}
        a_lid, a_side, a3 = img[(0.95, 1.07)], img[(1.05, 0.93)], img[(1.05, 1.07)]
        assert np.allclose(a3, expect)
        # the lid's own image and the side image always honour their walls
        assert np.allclose(0.5 * (vel[0] + a_lid), wall_vel[TOP])
        assert np.allclose(0.5 * (vel[0] + a_side), 0)
    # lid mode: exact no slip on the lid for the pair straddling it
    assert np.allclose(0.5 * (a_side + a3), wall_vel[TOP])


def test_periodic_copies_and_no_images_without_walls():
    """Periodic in x, no walls: the open y sides (neither periodic nor walled) give no
    images, not even to particles within reach of them (2, 3) or of a y side and a periodic
    x side at once (4: its periodic copy only, no corner image)."""
    pos = np.array([[0.02, 0.5], [0.5, 0.5], [0.5, 0.03], [0.4, 0.98], [0.97, 0.04]])
    vel = np.array([[1.0, 2.0], [0.0, 0.0], [0.3, -0.1], [0.2, 0.4], [-0.5, 0.6]])
    src, (pa, vk, vv, ra, pr), _, _ = ghosts(pos, vel, np.zeros(4, np.bool_),
                                             np.zeros((4, 2)), periodic=(True, False))
    assert sorted(src) == [0, 4]
    n = len(pos)
    images = {int(s): (pa[n + k], vv[n + k]) for k, s in enumerate(src)}
    assert np.allclose(images[0][0], [1.02, 0.5]) and np.allclose(images[0][1], vel[0])
    assert np.allclose(images[4][0], [-0.03, 0.04]) and np.allclose(images[4][1], vel[4])


def test_reflection_safety_net_mirrors_and_records_how_hard_it_acted():
    """guard.reflect: a particle past a wall comes back mirrored with its normal velocity
    reversed; the stats count it and keep the normal speeds and the depth past the wall;
    a particle inside, or past an open (periodic) side, is left alone."""
    from sphstudy.runner.guard import reflect, reflection_attributes
    lo, hi = np.zeros(2), np.ones(2)
    pos = np.array([[-0.01, 0.5], [0.5, 1.03], [0.5, 0.5], [1.2, 0.5]])
    vel = np.array([[-0.4, 0.1], [0.2, 0.8], [0.3, 0.3], [0.5, 0.0]])
    walls = np.array([True, False, True, True])     # left, right (open), bottom, top
    stats = np.zeros(4)
    pid = np.array([3, 0, 1, 2])                    # ids: the record is by particle id
    hit = np.zeros(4, np.int8)
    reflect(pos, vel, pid, 4, lo, hi, walls, stats, hit)
    reflect(np.array([[-0.01, 0.5]]), np.zeros((1, 2)), pid, 1, lo, hi, walls, stats, hit)
    np.testing.assert_allclose(pos, [[0.01, 0.5], [0.5, 0.97], [0.5, 0.5], [1.2, 0.5]])
    np.testing.assert_allclose(vel, [[0.4, 0.1], [0.2, -0.8], [0.3, 0.3], [0.5, 0.0]])
    assert hit.tolist() == [1, 0, 0, 1]             # particle 3 went out twice: one particle
    a = reflection_attributes(stats, hit, dx=0.02, U=2.0)
    assert a["wall_reflections"] == 3 and a["wall_reflected_particles"] == 2
    np.testing.assert_allclose([a["wall_reflection_speed_mean"], a["wall_reflection_speed_max"],
                                a["wall_reflection_depth_max"]], [0.2, 0.4, 1.5])
    no = reflection_attributes(np.zeros(4), np.zeros(3, np.int8), 0.02, 1.0)
    assert no["wall_reflection_speed_mean"] == 0.0 and no["wall_reflected_particles"] == 0


def test_a_box_narrower_than_twice_the_reach_gets_images_across_both_walls():
    """Where 2h + skin exceeds half the box (few particles, large h/dx), a particle within
    reach of both walls of an axis is imaged across each, corners included (N = 36 at
    h = 2 dx: reach 0.67 of the box; the images used to be across the low wall only, and
    the lid of a 4 x 4 cavity had none)."""
    side = 6
    c = (np.arange(side) + 0.5) / side
    pos = np.column_stack([a.ravel() for a in np.meshgrid(c, c)])
    reach = 4.0 / side
    n = len(pos)
    src, shift, mirror = make_ghosts(pos, n, LO, HI, np.zeros(2, np.bool_),
                                     np.ones(4, np.bool_), reach)
    have = {(int(s), int(mx), int(my)) for s, (mx, my) in zip(src, mirror)}
    need = set()
    for i, (x, y) in enumerate(pos):
        xs = [0] + [m for m, d in ((1, x), (2, 1 - x)) if d < reach]
        ys = [0] + [m for m, d in ((3, y), (4, 1 - y)) if d < reach]
        need |= {(i, mx, my) for mx in xs for my in ys if (mx, my) != (0, 0)}
    assert have == need and len(src) == len(need)
    assert any(mx == 2 for _, mx, _ in need) and any(my == 4 for _, _, my in need)
