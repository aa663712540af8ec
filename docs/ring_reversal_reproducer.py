"""MuJoCo 4.0.1 closed 1D flexcomp ring: bending force jumps when one vertex's turning flips sign.
Moves vertex 0 radially inward (others frozen); prints turning psi, radial passive force, and the
energy W = -int F dx.  Run with 'fix' to zero the stored |kb0| (straight-rest closed ring)."""
import math, sys, numpy as np, mujoco
V, R, r, E = 40, 1 / (2 * math.pi), 0.005, 1e6
h = 2 * R * math.sin(math.pi / V)
XML = f"""<mujoco><option timestep="0.002" integrator="discrete" solver="Newton" gravity="0 0 0"/>
<worldbody><flexcomp name="o" type="circle" dim="1" count="{V+1} 1 1" spacing="{h} {h} {h}"
 radius="{r}" mass="0.1" dof="{sys.argv[2] if len(sys.argv) > 2 else '2d'}" pos="0 0 {r}">
 <edge equality="true"/><contact contype="1" conaffinity="1" selfcollide="auto"/>
 <elasticity young="{E}" poisson="0.3"/></flexcomp></worldbody></mujoco>"""
m = mujoco.MjModel.from_xml_string(XML)
rec = m.flex_bending[1:1 + 10 * int(m.flex_bending[0])].reshape(-1, 10)
print("record 0 [a b c d k_b k_c |kb0_b| |kb0_c| k_dihedral dih0]:", rec[0].round(5))
if len(sys.argv) > 1 and sys.argv[1] == "fix":
    rec[:, 6:8] = 0.0  # straight rest curvature: energy k|kb|^2, continuous through psi = 0
d = mujoco.MjData(m)
b = m.flex_vertbodyid[0]; qa = m.jnt_qposadr[m.body_jntadr[b]]; da = m.body_dofadr[b]
u = -m.body_pos[b][:2] / np.linalg.norm(m.body_pos[b][:2])  # inward
W, Fp, prev = 0.0, 0.0, 0.0
print(" delta_mm  psi_deg   F_in_N     W_J")
for i, de in enumerate(np.linspace(0, 0.004, 41)):
    d.qpos[:] = m.qpos0; d.qpos[qa:qa + 2] += de * u
    mujoco.mj_forward(m, d)
    F = d.qfrc_spring[da:da + 2] @ u
    x = d.flexvert_xpos; e0 = x[0] - x[V - 1]; e1 = x[1] - x[0]
    psi = math.degrees(math.atan2(np.cross(e0, e1)[2], e0 @ e1))
    if i: W -= 0.5 * (F + Fp) * (de - prev)
    Fp, prev = F, de
    if i % 2 == 0 or abs(psi) < 1:
        print(f"{de*1e3:8.2f} {psi:8.3f} {F:9.4f} {W:10.3e}  ncon={d.ncon}")
