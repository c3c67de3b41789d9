1; % an Octave script file (the functions below are local to it)
%
% scripts/jcbb-golden/generate.m -- golden cases for naps-baselines' JCBB and NN.
%
% Generates random small data-association problems with a fixed seed, runs the
% REFERENCE implementation of Neira & Tardos' JCBB (and its nearest neighbour)
% on each, and writes the inputs and the reference's answers as one CSV line per
% case (format: fixtures/jcbb/README.md). The Rust test
% crates/baselines/tests/it/golden.rs reads the file and checks that naps-baselines
% gives the same pairings.
%
% The reference is NOT part of this repository. It is public MATLAB code:
%
%   repository  https://github.com/haransll/Robot_Localization_Using_CubatureKalmanFilter
%   commit      c0a157662d56ccd2884ad2d333195b95850127e2  ("first version"; the
%               directory SLAM_CALTECH was removed by the next commit)
%   directory   SLAM_CALTECH/TOOLS  (University of Zaragoza, J. Neira, J. Tardos, 2004)
%   used files  JCBB.m, NN.m, compute_compatibility.m, jointly_compatible.m,
%               joint_mahalanobis2.m, mahalanobis.m, obs_rows.m
%
% Get it with
%   git clone https://github.com/haransll/Robot_Localization_Using_CubatureKalmanFilter ref
%   git -C ref checkout c0a157662d56ccd2884ad2d333195b95850127e2
% and run (GNU Octave >= 6; written with 7.3.0):
%   octave --no-gui --quiet scripts/jcbb-golden/generate.m ref/SLAM_CALTECH/TOOLS fixtures/jcbb/golden.csv [CASES]
%
% What this driver does around the reference, and nothing more: it builds the
% reference's inputs (`prediction.h`, `prediction.HPH`, `observations.z`,
% `observations.R`, `observations.m`, `prediction.n`) and its global `chi2`
% table, calls the reference's `compute_compatibility`, `JCBB` and `NN`
% unchanged, and writes what they return. The prediction of the "slam" kinds
% is this driver's own range-bearing model (the one of naps-geometry):
%   h = (|f - t|, wrap(atan2(dy, dx) - theta)),
%   H_r = [-dx/r -dy/r 0; dy/q -dx/q -1], H_f = [dx/r dy/r; -dy/q dx/q],
% P block-diagonal (robot, then each a-priori feature), HPH = H P H'.
% The reference forms the innovation z - h without wrapping the bearing, so
% every generated bearing is kept within (-1.3, 1.3) rad of the heading.

args = argv();
if numel(args) < 2
  error("usage: generate.m REFERENCE_TOOLS_DIR OUT.csv [CASES]");
end
tools = args{1};
out_path = args{2};
n_cases = 300;
if numel(args) >= 3
  n_cases = str2double(args{3});
end
if ! exist(fullfile(tools, "JCBB.m"), "file")
  error("no JCBB.m in %s: give the reference's SLAM_CALTECH/TOOLS directory", tools);
end
% Appended at the end of the path, so the reference's helpers never shadow a
% core function; the seven files used do not clash with any.
addpath(tools, "-end");
for f = {"JCBB", "NN", "compute_compatibility", "jointly_compatible", "joint_mahalanobis2", "mahalanobis", "obs_rows"}
  w = which(f{1});
  if ! strncmp(w, canonicalize_file_name(tools), numel(canonicalize_file_name(tools)))
    error("%s resolves to %s, not to the reference in %s", f{1}, w, tools);
  end
end

SEED = 2001;
rand("state", SEED);
randn("state", SEED);

function a = wrap(a)
  % to (-pi, pi], as naps_geometry::wrap_angle
  if a > pi || a <= -pi
    a = a - 2 * pi * ceil((a - pi) / (2 * pi));
    if a <= -pi
      a = a + 2 * pi;
    end
  end
end

function u = unif(a, b)
  u = a + (b - a) * rand();
end

function S = rand_spd(s1, s2)
  t = pi * rand();
  c = cos(t); s = sin(t);
  Q = [c -s; s c];
  S = Q * diag([s1^2, s2^2]) * Q';
  S = (S + S') / 2;
end

function [h, Hr, Hf] = observe(x, f)
  dx = f(1) - x(1); dy = f(2) - x(2);
  q = dx^2 + dy^2; r = sqrt(q);
  h = [r; wrap(atan2(dy, dx) - x(3))];
  Hr = [-dx/r, -dy/r, 0; dy/q, -dx/q, -1];
  Hf = [dx/r, dy/r; -dy/q, dx/q];
end

function prediction = predict_slam(x, Prr, F, Pf)
  n = columns(F);
  d = 3 + 2 * n;
  P = zeros(d);
  P(1:3, 1:3) = Prr;
  H = zeros(2 * n, d);
  h = zeros(2 * n, 1);
  for k = 1:n
    o = 3 + 2 * k - 1 : 3 + 2 * k;
    P(o, o) = Pf(:, :, k);
    [hk, Hr, Hf] = observe(x, F(:, k));
    rows = 2 * k - 1 : 2 * k;
    h(rows) = hk;
    H(rows, 1:3) = Hr;
    H(rows, o) = Hf;
  end
  HPH = H * P * H';
  prediction.n = n;
  prediction.h = h;
  prediction.H = H;
  prediction.HPH = (HPH + HPH') / 2;
end

function Prr = robot_cov(sx, sy, st)
  rho = unif(-0.5, 0.5);
  Prr = [sx^2, rho*sx*sy, 0; rho*sx*sy, sy^2, 0; 0, 0, st^2];
end

function c = clutter()
  c = [unif(3, 20); unif(-1.0, 1.0)];
end

function Z = finish_scan(Z)
  % shuffle, keep 1..6 measurements
  if columns(Z) == 0
    Z = clutter();
  end
  Z = Z(:, randperm(columns(Z)));
  Z = Z(:, 1:min(6, columns(Z)));
end

% A scattered or gridded a-priori map seen from an uncertain pose: the
% measurements come from a sampled truth, with misses, clutter and
% occasionally inflated noise (borderline gates).
function c = slam_case(kind)
  x = [unif(-5, 5); unif(-5, 5); unif(-pi, pi)];
  switch kind
    case "grid"
      rows = randi(2); cols = randi([2, 4]);
      s = unif(1.5, 4);
      centre = unif(8, 14);
      F = zeros(2, 0);
      for i = 1:rows
        for j = 1:cols
          along = centre + (i - (rows + 1) / 2) * s;
          across = (j - (cols + 1) / 2) * s;
          F(:, end + 1) = x(1:2) + [cos(x(3)), -sin(x(3)); sin(x(3)), cos(x(3))] * [along; across];
        end
      end
      n = columns(F);
      Prr = robot_cov(unif(0.3, 1.0) * s, unif(0.3, 1.0) * s, unif(0.005, 0.05));
      Pf = zeros(2, 2, n);
      for k = 1:n
        Pf(:, :, k) = rand_spd(unif(0.05, 0.5), unif(0.05, 0.5));
      end
    otherwise % scatter, twins
      n = randi([1, 8]);
      if strcmp(kind, "twins")
        n = randi([2, 8]);
      end
      F = zeros(2, n);
      for k = 1:n
        rg = unif(4, 18); b = unif(-0.9, 0.9);
        F(:, k) = x(1:2) + rg * [cos(x(3) + b); sin(x(3) + b)];
      end
      Prr = robot_cov(unif(0.05, 1.5), unif(0.05, 1.5), unif(0.005, 0.08));
      Pf = zeros(2, 2, n);
      for k = 1:n
        Pf(:, :, k) = rand_spd(unif(0.05, 1.2), unif(0.05, 1.2));
      end
      if strcmp(kind, "twins")
        % feature k+1 is an exact copy of feature k in the a-priori map (the
        % truth samples both independently): exact ties in d2
        k = randi(n - 1);
        F(:, k + 1) = F(:, k);
        Pf(:, :, k + 1) = Pf(:, :, k);
      end
  end
  R = diag([unif(0.02, 0.5)^2, unif(0.002, 0.03)^2]);
  xt = x + chol(Prr)' * randn(3, 1);
  pd = unif(0.6, 1.0);
  Z = zeros(2, 0);
  for k = 1:n
    ft = F(:, k) + chol(Pf(:, :, k))' * randn(2, 1);
    if rand() < pd
      inflate = 1;
      if rand() < 0.15
        inflate = unif(1.5, 3);
      end
      Z(:, end + 1) = observe(xt, ft) + inflate * chol(R)' * randn(2, 1);
    end
  end
  for e = 1:randi([0, 2]) - 1
    Z(:, end + 1) = clutter();
  end
  Z = finish_scan(Z);
  m = columns(Z);
  c.kind = kind;
  c.robot = x;
  c.robot_cov = Prr;
  c.features = F;
  c.feature_covs = Pf;
  c.prediction = predict_slam(x, Prr, F, Pf);
  c.R = repmat(R, [1, 1, m]);
  c.Z = Z;
end

% Predictions given directly: random h (often clustered) and a random dense,
% correlated H P H'; a noise R per measurement.
function c = dense_case()
  n = randi([1, 8]);
  h = zeros(2, n);
  clustered = rand() < 0.5;
  for k = 1:n
    if clustered && k > 1
      h(:, k) = h(:, 1) + [unif(-1, 1); unif(-0.05, 0.05)];
    else
      h(:, k) = [unif(4, 18); unif(-0.9, 0.9)];
    end
  end
  A = randn(2 * n, 2 * n + 3);
  C = A * A';
  d = sqrt(diag(C));
  C = C ./ (d * d');
  sd = zeros(2 * n, 1);
  sd(1:2:end) = arrayfun(@(~) unif(0.05, 1.0), 1:n);
  sd(2:2:end) = arrayfun(@(~) unif(0.005, 0.05), 1:n);
  HPH = diag(sd) * C * diag(sd);
  HPH = (HPH + HPH') / 2;
  if n >= 2 && rand() < 0.25
    % an exact twin of feature k in every row and column
    k = randi(n - 1);
    a = 2 * k - 1 : 2 * k; b = a + 2;
    h(:, k + 1) = h(:, k);
    HPH(b, :) = HPH(a, :);
    HPH(:, b) = HPH(:, a);
    HPH(b, b) = HPH(a, a);
  end
  m = randi([1, 6]);
  R = zeros(2, 2, m);
  Z = zeros(2, m);
  % at most one measurement per feature; the rest near a random feature
  source = randperm(max(n, m));
  for j = 1:m
    R(:, :, j) = diag([unif(0.02, 0.4)^2, unif(0.002, 0.02)^2]);
    if source(j) <= n && rand() < 0.85
      k = source(j);
      a = 2 * k - 1 : 2 * k;
      Z(:, j) = h(:, k) + chol(HPH(a, a) + R(:, :, j))' * randn(2, 1) * unif(0.3, 1.5);
    else
      Z(:, j) = h(:, randi(n)) + [unif(-3, 3); unif(-0.2, 0.2)];
    end
  end
  c.kind = "dense";
  c.robot = []; c.robot_cov = []; c.features = []; c.feature_covs = [];
  c.prediction.n = n;
  c.prediction.h = h(:);
  c.prediction.HPH = HPH;
  % joint_mahalanobis2 also reads prediction.H (and returns its rows, unused
  % by the gate): with H = I the given HPH is the prediction's own covariance.
  c.prediction.H = eye(2 * n);
  c.R = R;
  c.Z = Z;
end

function s = nums(v)
  v = v(:)';
  if isempty(v)
    s = "";
  else
    s = sprintf("%.17g ", v);
    s = s(1:end - 1);
  end
end

function s = ints(v)
  s = sprintf("%d ", round(v(:)'));
  s = s(1:end - 1);
end

function v = upper(M)
  % the upper triangle of a symmetric matrix, row by row
  v = [];
  for i = 1:rows(M)
    v = [v, M(i, i:end)];
  end
end

function s = rowmajor(M)
  % a stack of matrices M(:, :, k), each row-major
  s = [];
  for k = 1:size(M, 3)
    s = [s, reshape(M(:, :, k)', 1, [])];
  end
end

global chi2;
global configuration;
kinds = {"scatter", "grid", "twins", "dense"};
weights = [0.3, 0.25, 0.15, 0.3];
probabilities = [0.95, 0.95, 0.95, 0.99, 0.9, 0.5];

fid = fopen(out_path, "w");
if fid < 0
  error("cannot write %s", out_path);
end
fprintf(fid, "# naps-baselines golden cases (format: fixtures/jcbb/README.md). Do not edit: regenerate.\n");
fprintf(fid, "# reference: haransll/Robot_Localization_Using_CubatureKalmanFilter@c0a157662d56ccd2884ad2d333195b95850127e2 SLAM_CALTECH/TOOLS/{JCBB,NN,compute_compatibility}.m\n");
fprintf(fid, "# generator: scripts/jcbb-golden/generate.m, seed %d, %d cases, GNU Octave %s\n", SEED, n_cases, OCTAVE_VERSION);
fprintf(fid, "case,kind,p,m,n,robot,robot_cov,features,feature_covs,r,z,h,hph_upper,chi2,jcbb,nn\n");
t0 = time();
for i = 1:n_cases
  u = rand();
  kind = kinds{find(u < cumsum(weights), 1)};
  p = probabilities(randi(numel(probabilities)));
  if strcmp(kind, "dense")
    c = dense_case();
  else
    c = slam_case(kind);
  end
  m = columns(c.Z);
  n = c.prediction.n;
  % the reference's global table: chi2(dof) = the p-quantile of chi-square(dof)
  chi2 = 2 * gammaincinv(p, (1:2 * m) / 2);
  observations.m = m;
  observations.z = c.Z(:);
  observations.R = zeros(2 * m);
  for j = 1:m
    observations.R(2 * j - 1 : 2 * j, 2 * j - 1 : 2 * j) = c.R(:, :, j);
  end
  % the reference does not wrap z - h: check that no pair needs it
  hb = c.prediction.h(2:2:end);
  if any(abs(c.Z(2, :)' - hb')(:) > 0.9 * pi)
    error("case %d: a bearing difference needs wrapping", i);
  end
  compatibility = compute_compatibility(c.prediction, observations);
  H_jcbb = JCBB(c.prediction, observations, compatibility);
  H_nn = NN(c.prediction, observations, compatibility);
  fprintf(fid, "%d,%s,%.17g,%d,%d,%s,%s,%s,%s,%s,%s,%s,%s,%s,%s,%s\n", i, c.kind, p, m, n, ...
          nums(c.robot), nums(reshape(c.robot_cov', 1, [])), nums(c.features), nums(rowmajor(c.feature_covs)), ...
          nums(rowmajor(c.R)), nums(c.Z), nums(c.prediction.h), nums(upper(c.prediction.HPH)), ...
          nums(chi2), ints(H_jcbb), ints(H_nn));
end
fclose(fid);
printf("%d cases written to %s in %.1f s\n", n_cases, out_path, time() - t0);
