function ref_npsauv(outdir, T_final)
% SIMnpsauv.m (MSS 736a3d1), ControlFlag 2 (3-D ALOS path following), its settings and waypoints,
% with the random walks of betaVc, Vc and wc removed (held at 20 deg, 0.3 m/s and 0.1 m/s). The
% loop is the script's, calling MSS's own functions; one row per second: t, u_com', x'.
clear ALOS3D
h = 0.05;
wpt.pos.x = [0   50  100   0  100, 200  400];
wpt.pos.y = [0  200  600 950 1300 1800 2200];
wpt.pos.z = [0   10  100 200  200  200  150];
psi = atan2(wpt.pos.y(2) - wpt.pos.y(1), wpt.pos.x(2) - wpt.pos.x(1));
U = 1; theta_d = 0; q_d = 0; psi_d = psi; r_d = 0;
Vc = 0.3; betaVc = deg2rad(20); wc = 0.1;
n = 1000; n_d = 1300;
x = [U; zeros(5,1); 0; 0; 0; 0; 0; psi; 0; 0; 0; 0; n];
[~, ~, M, B_delta] = npsauv();
W = diag([5 5 1 1]);
B_pseudo = invQR(W) * B_delta' * invQR(B_delta * invQR(W) * B_delta');
theta_int = 0; psi_int = 0;
zeta_theta = 0.8; wn_theta = 0.6; zeta_psi = 0.8; wn_psi = 1.0;
Omega_n = diag([wn_theta wn_psi]); Zeta = diag([zeta_theta zeta_psi]);
M = diag([M(5,5), M(6,6)]);
Kp = M .* Omega_n.^2; Kd = M .* (2 * Zeta .* Omega_n); Ki = (1/10) * Kp .* Omega_n;
Delta_h = 20; Delta_v = 20; gamma_h = 0.001; gamma_v = 0.001; M_theta = deg2rad(20); R_switch = 5; K_f = 0.4;
t = 0:h:T_final; rows = zeros(floor(T_final) + 1, 23); j = 0;
for i = 1:length(t)
    u = x(1); q = x(5); r = x(6); xn = x(7); yn = x(8); zn = x(9); theta = x(11); psi = x(12); n = x(17);
    [psi_ref, theta_ref] = ALOS3D(xn, yn, zn, Delta_h, Delta_v, gamma_h, gamma_v, M_theta, h, R_switch, wpt);
    [theta_d, q_d] = LOSobserver(theta_d, q_d, theta_ref, h, K_f);
    [psi_d, r_d] = LOSobserver(psi_d, r_d, psi_ref, h, K_f);
    tau5 = -Kp(1,1) * ssa(theta - theta_d) - Kd(1,1) * q - Ki(1,1) * theta_int;
    tau6 = -Kp(2,2) * ssa(psi - psi_d) - Kd(2,2) * r - Ki(2,2) * psi_int;
    if (n < n_d)
        n = n + 1;
    end
    u_com = [(1/u^2) * B_pseudo * [tau5 tau6]'; n];
    max_u = [deg2rad(20); deg2rad(20); deg2rad(20); deg2rad(20); 1500];
    u_com = sat(u_com, max_u);
    if mod(i - 1, 20) == 0; j = j + 1; rows(j, :) = [t(i), u_com', x']; end
    x = rk4(@npsauv, h, x, u_com, Vc, betaVc, wc);
    theta_int = theta_int + h * ssa(theta - theta_d);
    psi_int = psi_int + h * ssa(psi - psi_d);
end
write_rows(fullfile(outdir, 'npsauv_waypoint.csv'), ['t,ui_r,ui_s,ui_bp,ui_bs,ui_n,u,v,w,p,q,r,x,y,z,phi,theta,psi,' ...
    'x_delta_r,delta_s,delta_bp,delta_bs,n'], rows(1:j, :));
write_rows(fullfile(outdir, 'npsauv_waypoint_wpt.csv'), 'x,y,z', [wpt.pos.x(:), wpt.pos.y(:), wpt.pos.z(:)]);
end
