% expect: freqstudy::import_column_count
% A bus row of 10 columns (a case written for another tool, its last three cut off).
function mpc = small
mpc.version = '2';
mpc.baseMVA = 100;
mpc.bus = [
	1	3	0	0	0	0	1	1	0	230	1	1.1	0.9;
	2	1	50	10	0	0	1	1	0	230;
];
mpc.gen = [
	1	50	0	100	-100	1	100	1	100	0;
];
mpc.branch = [
	1	2	0.01	0.1	0.02	100	100	100	0	0	1	-360	360;
];
