% Independent reference for `tendon thesis-sweep`: a faithful transcription of the
% seed thesis' appendix code, run by GNU Octave (pinv, atan2d, cosd/sind, pchip are
% Octave's own).  F.2.1 = network "parallel", F.2.2 = network "pdm".
%
% Usage (from the shell):
%   octave-cli --no-gui --quiet tests/octave/thesis_sweep.m NETWORK MUSCLE.csv SCALE OUT.csv
%
% Only three things differ from the printed appendix code, all of them the product
% contract of SPEC.md rather than physics:
%   * the muscle force `actFit(L_M)` becomes `scale * pchip(angles, torques, -30 + 45*L_M)`
%     (the measured table comes from a CSV instead of ChickenFits.mat),
%   * plotting and the bookkeeping arrays (THETA, P1_p, ...) are dropped,
%   * the results are written as the contract's CSV.
% Everything else -- the sign of the first-pass element matrices, pinv on the free
% block, the stiffness ramps, `pa` overwritten by `del_tri` -- is the appendix code.
args = argv ();
network = args{1};
tbl = dlmread (args{2}, ",", 1, 0);
scale = str2double (args{3});
out = args{4};

L_M = linspace(0, 2, 100)';
init_FLR_CURVE = scale .* pchip(tbl(:, 1), tbl(:, 2), -30 + 45 .* L_M);
p4_pose = [2, 2.25, 4];
rows = zeros(300, 5);
loop_timer = tic;  % bench/compare reads the loop's time from stderr

if strcmp(network, "parallel")
  % ---------------- F.2.1 ----------------
  P_T1 = linspace(2, 6, 100)';
  D_K0 = linspace(0, 600, 100)';
  D_K1 = linspace(0, 300, 100)';
  D_K2 = linspace(0, 300, 100)';
  for pp = 1:length(p4_pose)
    for n = 1:length(L_M)
      p1 = [0, (-5 - L_M(n))];
      p2 = [0, 0];
      p3 = [-0.5, P_T1(n)];
      p4 = [0.5, p4_pose(pp)];
      th0 = atan2d(p2(2)-p1(2), p2(1)-p1(1));
      th1 = atan2d(p3(2)-p2(2), p3(1)-p2(1));
      th2 = atan2d(p4(2)-p2(2), p4(1)-p2(1));
      k0 = 300 + D_K0(n);
      k1 = 300 + D_K1(n);
      k2 = 300 + D_K2(n);
      f1x = 0; f1y = -init_FLR_CURVE(n);
      f2x = 0; f2y = 0; f3x = 0; f3y = 0; f4x = 0; f4y = 0;
      theta = [th0, th1, th2];
      k = [k0, k1, k2];
      K = cell(3, 1);
      for i = 1:length(theta)
        c = cosd(theta(i));
        s = sind(theta(i));
        m = [c^2 c*s;
             c*s s^2];
        M = repmat(m, [2, 2]);
        neg = [-ones(2, 2), ones(2, 2);
               ones(2, 2), -ones(2, 2)];
        M = M .* neg;
        K{i} = k(i) .* M;
      end
      zero = zeros(2, 2);
      row1 = 1:2; row2 = 3:4; col1 = 1:2; col2 = 3:4;
      glo_stiffmat = [K{1}(row1, col1) K{1}(row1, col2) zero zero;
                      K{1}(row2, col1) (K{1}(row2, col2)+K{2}(row1, col1)+K{3}(row1, col1)) K{2}(row1, col2) K{3}(row1, col2);
                      zero K{2}(row2, col1) K{2}(row2, col2) zero;
                      zero K{3}(row2, col1) zero K{3}(row2, col2)];
      F = [f1x; f1y; f2x; f2y; f3x; f3y; f4x; f4y];
      X = [0; 0; 0; 0; 0; 0; 0; 0];
      X12 = pinv(glo_stiffmat(1:4, 1:4)) * F(1:4, :);
      X(1:4, :) = X12(1:4);
      p1_p = p1 + X(1:2, :)';
      p2_p = p2 + X(3:4, :)';
      p3_p = p3 + X(5:6, :)';
      p4_p = p4 + X(7:8, :)';
      th0_p = atan2d(p2_p(2)-p1_p(2), p2_p(1)-p1_p(1));
      th1_p = atan2d(p3_p(2)-p2_p(2), p3_p(1)-p2_p(1));
      th2_p = atan2d(p4_p(2)-p2_p(2), p4_p(1)-p2_p(1));
      theta_p = [th0_p, th1_p, th2_p];
      K_p = cell(3, 1);
      for ii = 1:length(theta_p)
        c_p = cosd(theta_p(ii));
        s_p = sind(theta_p(ii));
        m_p = [c_p^2 c_p*s_p;
               c_p*s_p s_p^2];
        M_p = repmat(m_p, [2, 2]);
        neg = [ones(2, 2), -ones(2, 2);
               -ones(2, 2), ones(2, 2)];
        M_p = M_p .* neg;
        K_p{ii} = k(ii) .* M_p;
      end
      glo_stiffmat_p = [K_p{1}(row1, col1) K_p{1}(row1, col2) zero zero;
                        K_p{1}(row2, col1) (K_p{1}(row2, col2)+K_p{2}(row1, col1)+K_p{3}(row1, col1)) K_p{2}(row1, col2) K_p{3}(row1, col2);
                        zero K_p{2}(row2, col1) K_p{2}(row2, col2) zero;
                        zero K_p{3}(row2, col1) zero K_p{3}(row2, col2)];
      F34 = glo_stiffmat_p(5:8, 1:4) * X12;
      r = (pp - 1) * 100 + n;
      rows(r, :) = [n - 1, L_M(n), p4_pose(pp), sqrt(F34(1)^2 + F34(2)^2), sqrt(F34(3)^2 + F34(4)^2)];
    end
  end
elseif strcmp(network, "pdm")
  % ---------------- F.2.2 ----------------
  P_T1 = linspace(2, 6, 100)';
  P_I1 = linspace(0, 1, 100)';
  P_I2 = flip(linspace(0, 1, 100)');
  del_tri = linspace(-2, 2, 100)';
  D_K0 = linspace(0, 600, 100)';
  D_K1 = linspace(0, 600, 100)';
  t2_stiff = [-100, -75, 100];
  implant_h = 0.5;
  implant_stiff = 5000;
  tendon_tri_stiff = 900;
  tendon_stiff = 300;
  for pp = 1:length(p4_pose)
    for n = 1:length(L_M)
      p1 = [0, (-5 - L_M(n))];
      p2 = [0, (0 + P_I2(n))];
      pa = [-0.5, (implant_h + P_I1(n))];
      pa = [-0.5, (implant_h + del_tri(n))];
      pb = [0.5, (implant_h + P_I2(n))];
      p3 = [-0.5, P_T1(n)];
      p4 = [0.5, p4_pose(pp)];
      th0 = atan2d(p2(2)-p1(2), p2(1)-p1(1));
      tha = atan2d(pa(2)-p2(2), pa(1)-p2(1));
      thb = atan2d(pb(2)-p2(2), pb(1)-p2(1));
      thc = atan2d(pb(2)-pa(2), pb(1)-pa(1));
      th1 = atan2d(p3(2)-pa(2), p3(1)-pa(1));
      th2 = atan2d(p4(2)-pb(2), p4(1)-pb(1));
      k0 = tendon_stiff + D_K0(n);
      ka = tendon_tri_stiff;
      kb = tendon_tri_stiff;
      kc = implant_stiff;
      k1 = tendon_stiff + D_K1(n);
      k2 = tendon_stiff + t2_stiff(pp);
      f1x = 0; f1y = -init_FLR_CURVE(n);
      F = [f1x; f1y; 0; 0; 0; 0; 0; 0; 0; 0; 0; 0];
      X = zeros(12, 1);
      theta = [th0, tha, thb, thc, th1, th2];
      k = [k0, ka, kb, kc, k1, k2];
      K = cell(6, 1);
      for i = 1:length(theta)
        c = cosd(theta(i));
        s = sind(theta(i));
        m = [c^2 c*s;
             c*s s^2];
        M = repmat(m, [2, 2]);
        neg = [ones(2, 2), -ones(2, 2);
               -ones(2, 2), ones(2, 2)];
        M = M .* neg;
        K{i} = k(i) .* M;
      end
      zero = zeros(2, 2);
      row1 = 1:2; row2 = 3:4; col1 = 1:2; col2 = 3:4;
      glo_stiffmat = [K{1}(row1, col1) K{1}(row1, col2) zero zero zero zero;
                      K{1}(row2, col1) (K{1}(row2, col2)+K{2}(row1, col1)+K{3}(row1, col1)) K{2}(row1, col2) K{3}(row1, col2) zero zero;
                      zero K{2}(row2, col1) (K{2}(row2, col2)+K{4}(row1, col1)+K{5}(row1, col1)) K{4}(row1, col2) K{5}(row1, col2) zero;
                      zero K{3}(row2, col1) K{4}(row2, col1) (K{3}(row2, col2)+K{4}(row2, col2)+K{6}(row1, col1)) zero K{6}(row1, col2);
                      zero zero K{5}(row2, col1) zero K{5}(row2, col2) zero;
                      zero zero zero K{6}(row2, col1) zero K{6}(row2, col2)];
      X12ab = pinv(glo_stiffmat(1:8, 1:8)) * F(1:8, :);
      X(1:8, :) = X12ab(1:8);
      p1_p = p1 + X(1:2, :)';
      p2_p = p2 + X(3:4, :)';
      pa_p = pa + X(5:6, :)';
      pb_p = pb + X(7:8, :)';
      p3_p = p3 + X(9:10, :)';
      p4_p = p4 + X(11:12, :)';
      th0_p = atan2d(p2_p(2)-p1_p(2), p2_p(1)-p1_p(1));
      tha_p = atan2d(pa_p(2)-p2_p(2), pa_p(1)-p2_p(1));
      thb_p = atan2d(pb_p(2)-p2_p(2), pb_p(1)-p2_p(1));
      thc_p = atan2d(pb_p(2)-pa_p(2), pb_p(1)-pa_p(1));
      th1_p = atan2d(p3_p(2)-pa_p(2), p3_p(1)-pa_p(1));
      th2_p = atan2d(p4_p(2)-pb_p(2), p4_p(1)-pb_p(1));
      theta_p = [th0_p, tha_p, thb_p, thc_p, th1_p, th2_p];
      K_p = cell(6, 1);
      for ii = 1:length(theta_p)
        c_p = cosd(theta_p(ii));
        s_p = sind(theta_p(ii));
        m_p = [c_p^2 c_p*s_p;
               c_p*s_p s_p^2];
        M_p = repmat(m_p, [2, 2]);
        neg = [ones(2, 2), -ones(2, 2);
               -ones(2, 2), ones(2, 2)];
        M_p = M_p .* neg;
        K_p{ii} = k(ii) .* M_p;
      end
      glo_stiffmat_p = [K_p{1}(row1, col1) K_p{1}(row1, col2) zero zero zero zero;
                        K_p{1}(row2, col1) (K_p{1}(row2, col2)+K_p{2}(row1, col1)+K_p{3}(row1, col1)) K_p{2}(row1, col2) K_p{3}(row1, col2) zero zero;
                        zero K_p{2}(row2, col1) (K_p{2}(row2, col2)+K_p{4}(row1, col1)+K_p{5}(row1, col1)) K_p{4}(row1, col2) K_p{5}(row1, col2) zero;
                        zero K_p{3}(row2, col1) K_p{4}(row2, col1) (K_p{3}(row2, col2)+K_p{4}(row2, col2)+K_p{6}(row1, col1)) zero K_p{6}(row1, col2);
                        zero zero K_p{5}(row2, col1) zero K_p{5}(row2, col2) zero;
                        zero zero zero K_p{6}(row2, col1) zero K_p{6}(row2, col2)];
      F34 = glo_stiffmat_p(9:12, 1:8) * X12ab;
      r = (pp - 1) * 100 + n;
      rows(r, :) = [n - 1, L_M(n), p4_pose(pp), sqrt(F34(1)^2 + F34(2)^2), sqrt(F34(3)^2 + F34(4)^2)];
    end
  end
else
  error ("unknown network %s", network);
end
fprintf(stderr, "loop_seconds=%.9f\n", toc(loop_timer));

fid = fopen (out, "w");
fprintf (fid, "index,muscle_length,toe2_pose,force_toe1,force_toe2\n");
fprintf (fid, "%d,%.17g,%.17g,%.17g,%.17g\n", rows');
fclose (fid);
