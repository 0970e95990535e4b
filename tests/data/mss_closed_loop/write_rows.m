function write_rows(file, header, rows)
% Write a numeric table as CSV with a header line, 17 significant digits (round-trip exact).
fid = fopen(file, 'w');
fprintf(fid, '%s\n', header);
fmt = [repmat('%.17g,', 1, columns(rows) - 1), '%.17g\n'];
fprintf(fid, fmt, rows');
fclose(fid);
end
