function ref_otter(outdir, T_final)
% SIMotter.m (MSS 736a3d1), ControlFlag 2 (ALOS path following, straight lines), its settings and
% waypoints, with the measurement noise (0.01/0.001 randn) removed. The loop is the script's, line
% for line, calling MSS's own functions; one row per second: t, x' (MSS state order), n' [rad/s].
clear ALOSpsi
h = 0.05; mp = 25; rp = [0.05 0 -0.35]'; V_c = 0.3; beta_c = deg2rad(30);
wpt.pos.x = [0 0   150 150 -100 -100 200];
wpt.pos.y = [0 200 200 -50  -50  250 250];
wpt = addIntermediateWaypoints(wpt, 2);
Delta_h = 10; gamma_h = 0.001; R_switch = 5; K_f = 0.3;
psi0 = atan2(wpt.pos.y(2) - wpt.pos.y(1), wpt.pos.x(2) - wpt.pos.x(1));
[~,~,M,B_prop,n_min,n_max] = otter();
Binv = invQR(B_prop);
T = 1; K = T / M(6,6); wn = 1.5; zeta = 1.0;
Kp = M(6,6) * wn^2; Kd = M(6,6) * (2 * zeta * wn - 1/T); Td = Kd / Kp; Ti = 10 / wn;
T_n = 0.1; n = [0 0]';
x = zeros(12,1); x(12) = psi0;
z_psi = 0; psi_d = psi0; r_d = 0; a_d = 0;
t = 0:h:T_final; rows = zeros(floor(T_final) + 1, 15); j = 0;
for i = 1:length(t)
    r = x(6); xn = x(7); yn = x(8); psi = x(12);
    psi_ref = ALOSpsi(xn, yn, Delta_h, gamma_h, h, R_switch, wpt);
    [psi_d, r_d] = LOSobserver(psi_d, r_d, psi_ref, h, K_f);
    tau_X = 100;
    tau_N = (T/K) * a_d + (1/K) * r_d - Kp * (ssa(psi - psi_d) + Td * (r - r_d) + (1/Ti) * z_psi);
    u = Binv * [tau_X; tau_N];
    n_c = sign(u) .* sqrt(abs(u));
    n_c = satlim(n_c, n_min, n_max);
    if mod(i - 1, 20) == 0; j = j + 1; rows(j, :) = [t(i), x', n']; end
    x = rk4(@otter, h, x, n, mp, rp, V_c, beta_c);
    n = n + h/T_n * (n_c - n);
    n = satlim(n, n_min, n_max);
    z_psi = z_psi + h * ssa(psi - psi_d);
end
write_rows(fullfile(outdir, 'otter_waypoint.csv'), 't,u,v,w,p,q,r,x,y,z,phi,theta,psi,n_left,n_right', rows(1:j, :));
write_rows(fullfile(outdir, 'otter_waypoint_wpt.csv'), 'x,y', [wpt.pos.x(:), wpt.pos.y(:)]);
end
