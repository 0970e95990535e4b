function ref_remus100(outdir, T_final)
% SIMremus100.m (MSS 736a3d1), ControlFlag 4 (3-D ALOS path following), KinematicsFlag 1 (Euler
% angles), its settings and waypoints, with the noise on Vc and betaVc removed and the current held
% at the script's values until its first change (Vc = 0.5 m/s, betaVc = 150 deg, wc = 0.1 m/s; the
% script turns betaVc after 500 s and raises Vc after 800 s). The loop is the script's, calling
% MSS's own functions; one row per second: t, ui' (delta_r, delta_s as passed, n_p), x'.
clear integralSMCheading ALOS3D ALOSpsi
h = 0.05;
wpt.pos.x = [0  -20 -100   0  200, 200  400];
wpt.pos.y = [0  200  600 950 1300 1800 2200];
wpt.pos.z = [0   10  100 100   50   50   50];
psi = atan2(wpt.pos.y(2) - wpt.pos.y(1), wpt.pos.x(2) - wpt.pos.x(1));
U = 1; theta_d = 0; q_d = 0; psi_d = psi; r_d = 0; a_d = 0;
x = [U; zeros(5,1); 0; 0; 0; 0; 0; psi];
Vc = 0.5; betaVc = deg2rad(150); wc = 0.1;
n_max = 1525; n_rate = 0.1; n_p = 1000; n_d = 1300;
delta_max = deg2rad(20);
theta_int = 0;
[~,~,Mauv] = remus100();
w_theta = 0.8;
Kp_theta = Mauv(5,5) * w_theta^2; Kd_theta = Mauv(5,5) * 2 * 0.8 * w_theta; Ki_theta = Kp_theta * w_theta / 10;
K_yaw = 5 / 20; T_yaw = 1; r_max = deg2rad(5.0); phi_b = 0.1;
K_d = 0; K_sigma = 0.05;
Delta_h = 20; Delta_v = 20; gamma_h = 0.001; gamma_v = 0.001; M_theta = deg2rad(20); R_switch = 5; K_f = 0.5;
t = 0:h:T_final; rows = zeros(floor(T_final) + 1, 16); j = 0;
for i = 1:length(t)
    u = x(1); q = x(5); r = x(6); xn = x(7); yn = x(8); zn = x(9); theta = x(11); psi = x(12);
    delta_r = integralSMCheading(psi, r, psi_d, r_d, a_d, K_d, K_sigma, 1, phi_b, K_yaw, T_yaw, h);
    delta_r = sat(delta_r, delta_max);
    delta_s = -Kp_theta * ssa(theta - theta_d) - Kd_theta * q - Ki_theta * theta_int;
    delta_s = sat(delta_s, delta_max);
    [psi_ref, theta_ref] = ALOS3D(xn, yn, zn, Delta_h, Delta_v, gamma_h, gamma_v, M_theta, h, R_switch, wpt);
    [theta_d, q_d] = LOSobserver(theta_d, q_d, theta_ref, h, K_f);
    [psi_d, r_d] = LOSobserver(psi_d, r_d, psi_ref, h, K_f);
    r_d = sat(r_d, r_max);
    if n_p < n_d
        n_p = n_p + n_rate;
    elseif n_p > n_d
        n_p = n_p - n_rate;
    end
    n_p = sat(n_p, n_max);
    ui = [delta_r -delta_s n_p]';
    if mod(i - 1, 20) == 0; j = j + 1; rows(j, :) = [t(i), ui', x']; end
    x = rk4(@remus100, h, x, ui, Vc, betaVc, wc);
    theta_int = theta_int + h * ssa(theta - theta_d);
end
write_rows(fullfile(outdir, 'remus100_waypoint.csv'), ...
    't,delta_r,delta_s,n,u,v,w,p,q,r,x,y,z,phi,theta,psi', rows(1:j, :));
write_rows(fullfile(outdir, 'remus100_waypoint_wpt.csv'), 'x,y,z', [wpt.pos.x(:), wpt.pos.y(:), wpt.pos.z(:)]);
end
