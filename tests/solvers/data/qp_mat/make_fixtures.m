% Writes the small .mat fixtures of tests/solvers/qp/qp_mat_file_test.cc (GNU Octave):
%   octave --no-gui -q make_fixtures.m
% The problem: min ½xᵀPx + qᵀx + r s.t. l ≤ Ax ≤ u with n = 2, m = 3.
P = [4 1; 1 2]; q = [1; 1]; r = 0.5; A = [1 1; 1 0; 0 1]; l = [1; 0; 0]; u = [1; 0.7; 1e20];
n = 2; m = 3;
% Sparse storage, column vectors, double scalars: the layout of the benchmark sets.
Ps = sparse(P); As = sparse(A);
s = struct('P', Ps, 'q', q, 'r', r, 'A', As, 'l', l, 'u', u, 'n', n, 'm', m);
save('-v7', 'sparse_ok.mat', '-struct', 's');
% Dense matrices, row vectors, integer scalars, single-precision q: also valid.
s = struct('P', P, 'q', single(q'), 'r', r, 'A', A, 'l', l', 'u', u', 'n', int32(n), 'm', uint8(m));
save('-v7', 'dense_ok.mat', '-struct', 's');
% Broken files, one fault each.
s = struct('P', Ps, 'r', r, 'A', As, 'l', l, 'u', u, 'n', n, 'm', m);
save('-v7', 'missing_q.mat', '-struct', 's');
s = struct('P', Ps, 'q', q, 'r', r, 'A', As, 'l', l, 'u', [1; 2], 'n', n, 'm', m);
save('-v7', 'short_u.mat', '-struct', 's');
s = struct('P', Ps, 'q', q, 'r', r, 'A', sparse([1 1 1; 1 0 0; 0 1 0]), 'l', l, 'u', u, 'n', n, 'm', m);
save('-v7', 'wide_A.mat', '-struct', 's');
s = struct('P', Ps, 'q', q + 1i, 'r', r, 'A', As, 'l', l, 'u', u, 'n', n, 'm', m);
save('-v7', 'complex_q.mat', '-struct', 's');
s = struct('P', Ps, 'q', q, 'r', 'zero', 'A', As, 'l', l, 'u', u, 'n', n, 'm', m);
save('-v7', 'char_r.mat', '-struct', 's');
s = struct('P', Ps, 'q', q, 'r', r, 'A', As, 'l', l, 'u', u, 'n', 3, 'm', m);
save('-v7', 'wrong_n.mat', '-struct', 's');
s = struct('P', Ps, 'q', q, 'r', r, 'A', As, 'l', [1; 0.8; 0], 'u', u, 'n', n, 'm', m);
save('-v7', 'l_above_u.mat', '-struct', 's');
fid = fopen('not_a_mat.mat', 'w'); fprintf(fid, 'not a mat file\n'); fclose(fid);
