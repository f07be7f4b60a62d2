# Free-ball model parameters: real air (as config/ball.yaml) on the paper's concrete floor
# (restitution of Table II, grip bounces, rolling deceleration assumed small on smooth concrete).
ball:
  mass: {value: 0.4336, unit: kg, range: [0.05, 2.0], source: "paper Table II (433.6 g)"}
  radius: {value: 0.1155, unit: m, range: [0.02, 0.5], source: "paper Table II (11.55 cm)"}
  restitution: {value: 0.84, unit: "1", range: [0.01, 0.99], source: "paper Table II (COR eps_z on concrete); FIFA Quality Programme for Football Turf, vertical ball rebound: a drop from 2.0 m must rebound 0.60-0.85 m, eps = sqrt(h_r / h_d) = 0.55-0.65; mid-range 0.60"}
  alpha: {value: 0.83, unit: "1", range: [0.05, 5.0], source: "paper Table II (correction factor, I_G = alpha m R^2; a ball property)"}
  spin_z_restitution: {value: 0.84, unit: "1", range: [0.0, 1.0], source: "paper eq. 14 (T uses eps_z for the spin about z)"}
  gravity: {value: 9.81, unit: m/s^2, range: [9.7, 9.9], source: "paper section II-A"}
  rolling_speed: {value: 0.05, unit: m/s, range: [0.001, 1.0], source: "assumed (rebound speed below which the ball rolls; a 0.05 m/s rebound rises 0.13 mm)"}
  air_density: {value: 1.2, unit: kg/m^3, range: [0.0, 1.5], source: "ISA sea level at 20 C (1.204 kg/m^3); 0 turns the air off (the paper's model)"}
  drag_coefficient_subcritical: {value: 0.48, unit: "1", range: [0.0, 1.0], source: "Goff & Carre 2010 (Eur. J. Phys. 31:775): C_d 0.45-0.5 below the drag crisis for a size-5 ball at 5-12 m/s; mid-range"}
  drag_coefficient_supercritical: {value: 0.15, unit: "1", range: [0.0, 1.0], source: "Asai & Seo 2013 (SpringerPlus 2:171): supercritical C_d of modern size-5 balls 0.12-0.2"}
  drag_crisis_speed: {value: 17.0, unit: m/s, range: [5.0, 40.0], source: "Asai & Seo 2013: critical Re 2.2-3.3e5, i.e. 14-21 m/s for D = 0.231 m in air (nu = 1.5e-5 m^2/s); mid-range"}
  drag_crisis_width: {value: 1.5, unit: m/s, range: [0.1, 10.0], source: "assumed (logistic width of the drop through the crisis: Asai & Seo 2013 show it over ~5 m/s, i.e. ~3 widths)"}
  lift_coefficient_max: {value: 0.30, unit: "1", range: [0.0, 1.0], source: "Asai et al. 2007 (Sports Eng. 10:101) and Goff & Carre 2010: C_L ~0.2-0.3 at S = 0.1-0.5"}
  lift_spin_ratio_scale: {value: 0.10, unit: "1", range: [0.01, 2.0], source: "fit of C_L = C_L,max (1 - exp(-S / S_0)) to those data: C_L = 0.19 at S = 0.1, 0.26 at 0.2, 0.30 at 0.5"}
  spin_decay_time: {value: 20.0, unit: s, range: [0.1, 1000.0], source: "assumed (no published soccer-ball value found; the aerodynamic torque is small against the lift, so the spin barely decays over a 2 s flight)"}
  bounce_friction: {value: 1000000.0, unit: "1", range: [0.0, 1000000.0], source: "paper section II-B: the ball grips at every bounce (no slip at take-off); 1e6 never slides"}
  rolling_deceleration: {value: 0.1, unit: m/s^2, range: [0.0, 10.0], source: "assumed (rolling resistance on smooth concrete, a few times lower than on turf)"}
