function ref_mariner(outdir, T_final)
% SIMmariner.m (MSS 736a3d1), ControlFlag 2 (LOS course autopilot with waypoint switching and the
% 5-state EKF), its settings and waypoints, with the measurement noise removed. The loop is the
% script's, calling MSS's own functions; one row per second: t, x' (MSS state order), delta_c.
clear LOSchi EKF_5states
h = 0.05; Z = 2;
wpt.pos.x = [0 2000 5000 3000 6000 10000]';
wpt.pos.y = [0 0 5000  8000 12000 12000]';
Delta_h = 500; R_switch = 400; K_f = 0.2;
wn = 0.05; T = 107.3; K = 0.185;
Kp = (T/K) * wn^2; Td = T/(K*Kp) * (2*1*wn - 1/T); Ti = 10 / wn;
psi0 = atan2(wpt.pos.y(2) - wpt.pos.y(1), wpt.pos.x(2) - wpt.pos.x(1));
x = [0 0 0 0 0 psi0 0]'; U0 = 7.7175;
e_int = 0; delta_c = 0; chi_d = x(6); omega_chi_d = 0;
x_prd_init = [x(4) x(5) U0 x(6) 0]'; x_hat = x_prd_init;
t = 0:h:T_final; rows = zeros(floor(T_final) + 1, 9); j = 0;
for i = 1:length(t)
    xpos = x(4); ypos = x(5);
    chi_hat = x_hat(4); omega_chi_hat = x_hat(5);
    chi_ref = LOSchi(xpos, ypos, Delta_h, R_switch, wpt);
    [chi_d, omega_chi_d] = LOSobserver(chi_d, omega_chi_d, chi_ref, h, K_f);
    omega_chi_d = sat(omega_chi_d, deg2rad(1));
    e = ssa(chi_hat - chi_d);
    delta_PID = (1/K) * omega_chi_d - Kp * (e + Td * (omega_chi_hat - omega_chi_d) + (1/Ti) * e_int);
    delta_c = sat(delta_c, deg2rad(40));
    if mod(i - 1, 20) == 0; j = j + 1; rows(j, :) = [t(i), x', delta_c]; end
    x = rk4(@mariner, h, x, delta_c);
    e_int = e_int + h * e;
    delta_c = delta_c + h * (delta_PID - delta_c) / 1.0;
    x_hat = EKF_5states(xpos, ypos, h, Z, 'NED', 100*diag([0.1,0.1]), 1000*diag([1 1]), 0.00001, 0.00001, x_prd_init);
end
write_rows(fullfile(outdir, 'mariner_waypoint.csv'), 't,du,v,r,x,y,psi,x_delta,delta_c', rows(1:j, :));
write_rows(fullfile(outdir, 'mariner_waypoint_wpt.csv'), 'x,y', [wpt.pos.x(:), wpt.pos.y(:)]);
end
