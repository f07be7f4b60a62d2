# Free-ball model parameters (paper section II; the air and turf: doc/air.md). Each entry: value, unit, inclusive
# range, source. This file is the shipped default: a size-5 ball in real air on FIFA-standard
# artificial turf, because that is where an MSL robot plays. config/ball_paper.yaml is the paper's
# model (no air, the concrete floor on which Table II was measured, grip bounces, endless roll);
# config/ball_concrete.yaml is real air on that concrete floor. The field surface sets
# restitution, spin_z_restitution, bounce_friction and rolling_deceleration.
# Calibrate to your own ball: mass on a scale, radius from the circumference (R = s / 2 pi),
# restitution from successive drop heights (eq. 2: eps = sqrt(h_after / h_before)), alpha from a
# fit of measured bounces (the paper's Appendix A).
ball:
  mass: {value: 0.4336, unit: kg, range: [0.05, 2.0], source: "paper Table II (433.6 g)"}
  radius: {value: 0.1155, unit: m, range: [0.02, 0.5], source: "paper Table II (11.55 cm)"}
  restitution: {value: 0.60, unit: "1", range: [0.01, 0.99], source: "FIFA Quality Programme for Football Turf, vertical ball rebound: a drop from 2.0 m must rebound 0.60-0.85 m, eps = sqrt(h_r / h_d) = 0.55-0.65; mid-range 0.60"}
  alpha: {value: 0.83, unit: "1", range: [0.05, 5.0], source: "paper Table II (correction factor, I_G = alpha m R^2; a ball property)"}
  spin_z_restitution: {value: 0.60, unit: "1", range: [0.0, 1.0], source: "paper eq. 14 convention (T uses eps_z for the spin about z), with the turf's eps_z"}
  gravity: {value: 9.81, unit: m/s^2, range: [9.7, 9.9], source: "paper section II-A"}
  rolling_speed: {value: 0.05, unit: m/s, range: [0.001, 1.0], source: "assumed (rebound speed below which the ball rolls; a 0.05 m/s rebound rises 0.13 mm)"}
  air_density: {value: 1.2, unit: kg/m^3, range: [0.0, 1.5], source: "ISA sea level at 20 C (1.204 kg/m^3); 0 turns the air off (the paper's model)"}
  drag_coefficient_subcritical: {value: 0.501, unit: "1", range: [0.0, 1.0], source: "Goff & Carre 2010 (Eur. J. Phys. 31:775), C_d(v) = 0.155 + 0.346 / (1 + exp((v - 12.19) / 1.309)) (their fit to wind-tunnel data of Teamgeist balls): 0.501 below the crisis; held at this value in the fit to the measured flights of test/fixtures/measured_flights.yaml (at 10-21 m/s they do not determine it)"}
  drag_coefficient_supercritical: {value: 0.155, unit: "1", range: [0.0, 1.0], source: "Goff & Carre 2010 (Eur. J. Phys. 31:775), C_d(v) fit above: 0.155 above the crisis; kept in the fit to measured flights (see drag_crisis_speed)"}
  drag_crisis_speed: {value: 11.66, unit: m/s, range: [5.0, 40.0], source: "fitted by turtle_kick/app/air_fit.py to the measured flights of test/fixtures/measured_flights.yaml (Mencke et al. 2020, Am. J. Phys. 88:934, digitised; RMS 0.09 m no spin, 0.10 m with 46 rad/s side spin), with the other drag entries Goff & Carre 2010's; 95 % interval [11.49, 11.82] (Goff & Carre 2010: 12.19)"}
  drag_crisis_width: {value: 1.309, unit: m/s, range: [0.1, 10.0], source: "Goff & Carre 2010 (Eur. J. Phys. 31:775), C_d(v) fit above: logistic width 1.309 m/s"}
  lift_coefficient_max: {value: 0.485, unit: "1", range: [0.0, 1.0], source: "fitted by turtle_kick/app/air_fit.py to the measured flights of test/fixtures/measured_flights.yaml (Mencke et al. 2020, Am. J. Phys. 88:934, digitised; RMS 0.09 m no spin, 0.10 m with 46 rad/s side spin), with lift_spin_ratio_scale 0.10; 95 % interval [0.473, 0.497] (C_L = 0.45 at the kick's S = 0.26)"}
  lift_spin_ratio_scale: {value: 0.10, unit: "1", range: [0.01, 2.0], source: "fit of the shape C_L = C_L,max (1 - exp(-S / S_0)) to Asai et al. 2007 (Sports Eng. 10:101) and Goff & Carre 2010: C_L = 0.19 at S = 0.1, 0.26 at 0.2, 0.30 at 0.5 (its scale is lift_coefficient_max)"}
  spin_decay_time: {value: 20.0, unit: s, range: [0.1, 1000.0], source: "assumed (no published soccer-ball value found; the aerodynamic torque is small against the lift, so the spin barely decays over a 2 s flight)"}
  bounce_friction: {value: 0.6, unit: "1", range: [0.0, 1000000.0], source: "assumed (ball on artificial turf; sliding friction of rubber-like covers on turf fibres is ~0.5-0.7); 1e6 is the paper's grip bounce"}
  rolling_deceleration: {value: 0.77, unit: m/s^2, range: [0.0, 10.0], source: "FIFA Quality Programme ball roll test: released on a ramp from 1 m height the ball must roll 4-10 m; it leaves the ramp at v^2 = 2 g h / (1 + alpha) = 10.7 m^2/s^2 (rolling, I = alpha m R^2), so a = v^2 / (2 d) = 1.34-0.54 m/s^2; the value for the mid-range 7 m"}
