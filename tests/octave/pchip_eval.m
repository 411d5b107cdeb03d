% Reference for the PCHIP tests: Octave's own pchip on several data sets.
% Usage: octave-cli pchip_eval.m DATA.csv QUERY.csv OUT.csv
%   DATA:  header, rows set,x,y      QUERY: header, rows set,xi
%   OUT:   header, rows set,xi,yi
args = argv ();
d = dlmread (args{1}, ",", 1, 0);
q = dlmread (args{2}, ",", 1, 0);
fid = fopen (args{3}, "w");
fprintf (fid, "set,xi,yi\n");
for s = unique (q(:, 1))'
  sel = d(:, 1) == s;
  qs = q(q(:, 1) == s, 2);
  yi = pchip (d(sel, 2), d(sel, 3), qs);
  fprintf (fid, "%d,%.17g,%.17g\n", [repmat(s, numel (qs), 1), qs, yi(:)]');
end
fclose (fid);
