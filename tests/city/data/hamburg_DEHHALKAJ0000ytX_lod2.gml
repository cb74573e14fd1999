<?xml version='1.0' encoding='UTF-8'?>
<CityModel xmlns="http://www.opengis.net/citygml/2.0" xmlns:gml="http://www.opengis.net/gml" xmlns:bldg="http://www.opengis.net/citygml/building/2.0" xmlns:gen="http://www.opengis.net/citygml/generics/2.0" xmlns:xlink="http://www.w3.org/1999/xlink">
  <gml:boundedBy>
    <gml:Envelope srsName="epsg:25832" srsDimension="3">
      <gml:lowerCorner>564765.549 5934061.428 20.351</gml:lowerCorner>
      <gml:upperCorner>564778.632 5934076.269 44.783</gml:upperCorner>
    </gml:Envelope>
  </gml:boundedBy>
  <cityObjectMember><bldg:Building xmlns:app="http://www.opengis.net/citygml/appearance/2.0" gml:id="DEHHALKAJ0000ytX">
			<creationDate>2023-12-10</creationDate>
			<app:appearance>
				<app:Appearance>
					<app:theme>rgbTexture</app:theme>
					<app:surfaceDataMember>
						<app:ParameterizedTexture>
							<app:imageURI>images\f0659a24-562c-45ec-8d08-4af539506f2c.jpg</app:imageURI>
							<app:target uri="#UUID_9cfc105c-4112-4b62-879b-922cc92bcf87">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_386c5179-e251-4905-8e89-6b6cffb5fe53">0.854821 0.923524 0.976892 0.796631 0.976801 0.951712 0.976797 0.967840 0.966035 0.965394 0.965207 0.965198 0.957559 0.963436 0.953324 0.962486 0.935098 0.958294 0.892860 0.948605 0.855157 0.923742 0.854821 0.923524</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_f15cac24-79d6-4b4e-bbff-c1505496aabd">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_6e92cc69-c242-4a19-90b1-7596d8defe28">0.880295 0.952748 0.861747 0.948537 0.853484 0.946493 0.854807 0.923674 0.855157 0.923742 0.892860 0.948605 0.892425 0.955523 0.888000 0.954530 0.880295 0.952748</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_da2ab584-e8b4-4ba8-8510-02a6aedb24cc">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_7f5eb112-1f13-4ea2-b97e-ca740a568f6b">0.855157 0.923742 0.854807 0.923674 0.854821 0.923524 0.855157 0.923742</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_35bb73c2-3fa4-4252-9fe7-fa3005eafb70">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_9206549a-10d5-48cb-a3b9-880d296b1942">0.861747 0.948537 0.853470 0.946644 0.853484 0.946493 0.861747 0.948537</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_45140c73-d939-4cf7-81f3-ff7392f6fd1e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_52dcf261-ef96-4f81-9441-54360439c04c">0.872646 0.619200 0.874245 0.591936 0.894402 0.597243 0.902260 0.599332 0.909969 0.601350 0.912827 0.602108 0.925081 0.605333 0.924596 0.613259 0.872646 0.619200</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_be260f9d-aa78-46cd-9439-a856e15324bc">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_ccbbbe4e-f708-457f-ac73-6d37fb030335">0.979024 0.627567 0.982611 0.628503 0.993129 0.631263 0.995729 0.631937 0.998198 0.632632 0.995748 0.651406 0.976892 0.796631 0.959005 0.766198 0.951898 0.754092 0.872742 0.619355 0.924596 0.613259 0.966651 0.624314 0.979024 0.627567</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_4893d65e-d5a3-4132-a96a-003028acea73">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_072d737c-1eac-43e2-bad7-c6c8b7c71950">0.872742 0.619355 0.872646 0.619200 0.924596 0.613259 0.872742 0.619355</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_5687df52-15b4-4a52-b6e7-ecc727b2d5e6">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_cc883c0c-53cc-4086-a705-414c362cedd6">0.872742 0.619355 0.951898 0.754092 0.959005 0.766198 0.976892 0.796631 0.854821 0.923524 0.872742 0.619355</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_ec39b7a6-26e5-46b8-a006-e1cf503226e4">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_d0e133ad-cf51-4ef0-9aba-eb321702a599">0.872742 0.619355 0.854821 0.923524 0.872628 0.619319 0.872742 0.619355</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_7853099d-0e15-4aa0-bfe0-7f789d631a95">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_de2fe9e1-ba28-4b8f-8996-9525ddbbfb7c">0.872742 0.619355 0.872628 0.619319 0.872646 0.619200 0.872742 0.619355</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_0da78c9d-0df8-48c6-8608-183d7514ae21">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_6853ec33-a1d3-4e77-a52d-7598e64d47c1">0.337462 0.918314 0.343904 0.918049 0.416763 0.917954 0.343892 0.918289 0.337462 0.918314</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_14f19502-077a-46ca-9d1d-3a7bac05cef7">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_f99c1c36-ad05-411f-9fbe-ac5dc9467ceb">0.343904 0.918049 0.337462 0.918314 0.336328 0.918072 0.343904 0.918049</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_63045c6f-6016-4bfc-875a-4f707ea924d2">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_41340e40-4c65-4284-86e1-f0963c117250">0.496589 0.967522 0.490162 0.964924 0.487384 0.963146 0.416763 0.917954 0.487449 0.961821 0.496589 0.967522</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_c2d75f1e-9c9c-4c95-b7b2-bd58ee5b4de4">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_be4a3643-aedf-46c0-a2d2-ecfc73d1b88b">0.416763 0.917954 0.487384 0.963146 0.490162 0.964924 0.487343 0.963771 0.416763 0.917954</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_918b1be2-9af8-4b39-830b-2a3116e1cef1">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_13e30e2e-c890-41d2-ad98-2a7a46349a1a">0.487343 0.963771 0.484452 0.962611 0.416763 0.917954 0.487343 0.963771</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_04994aee-5fd7-4cb2-a818-bcee2d2dafb7">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_c90cfe60-efeb-42a8-be95-9b1f857cc41b">0.484452 0.962611 0.415908 0.934948 0.416763 0.917954 0.484452 0.962611</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_b9483403-0fd0-4d1c-a2f1-ac392fbbdec3">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_025ec635-9ad6-4512-b0b8-9e8591b48d00">0.415908 0.934948 0.343825 0.919661 0.416763 0.917954 0.415908 0.934948</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_16fee0bc-a483-4746-935a-c60d5e439bd8">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_639c6a1d-8a18-4203-82e4-da6d5b05a468">0.343892 0.918289 0.343825 0.919661 0.343755 0.919639 0.343892 0.918289</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_f94ebc71-ec2f-4a57-a677-a8ac6a381c3c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_2b63a313-80ea-40be-8ca6-d2cb40947f3b">0.416763 0.917954 0.343825 0.919661 0.343892 0.918289 0.416763 0.917954</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_d913b0d2-4d6e-461e-83ff-fa074062782c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_555a848c-058c-42a3-88b1-56d8244b7e2c">0.343892 0.918289 0.343755 0.919639 0.337462 0.918314 0.343892 0.918289</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_6be1b6f8-03bf-4e1d-a8f7-f65017b5adf5">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_83d53116-c28a-49af-b30e-61689cbf889d">0.475449 0.910388 0.471575 0.909767 0.475464 0.910236 0.475449 0.910388</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_17a6a623-cf55-4e4e-a2ee-6be45cc917f3">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_ee4aedd4-85ed-44e1-ae6b-ec5e122701f8">0.476743 0.887058 0.476840 0.886931 0.476802 0.887085 0.476743 0.887058</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_376d4bf5-fe6c-4cb1-bdb3-74a0a238bc8d">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_e0265d82-12ba-48e5-a032-0916d7398559">0.454801 0.907100 0.446497 0.905797 0.439613 0.904707 0.435656 0.904064 0.436105 0.897071 0.476480 0.887008 0.476840 0.886931 0.476743 0.887058 0.471575 0.909767 0.461883 0.908217 0.454801 0.907100</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_ac86e41d-7b7d-44b5-960f-f84daf748143">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_13406dc5-2ce8-4fca-9b49-a3a8ccde852f">0.476802 0.887085 0.475464 0.910236 0.471575 0.909767 0.476802 0.887085</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_91c94a77-381a-46ca-b29f-9b9dfb88e103">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_c196f3e3-58b9-4b95-af23-4018684fb654">0.476826 0.887084 0.475464 0.910236 0.476802 0.887085 0.476826 0.887084</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_18ed1d4e-ed77-40cc-9230-2aa6248340e4">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_7bd952e3-5af4-4080-9dbe-0e927be8c224">0.476826 0.887084 0.476802 0.887085 0.476840 0.886931 0.476826 0.887084</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_644850bf-d379-4c44-bfe9-e77393f1788f">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_56d497d8-bbc0-4c1b-a7ef-ee0d78732385">0.389442 0.889691 0.374579 0.887358 0.374143 0.887287 0.369677 0.886589 0.364780 0.885790 0.361157 0.885236 0.355747 0.884372 0.351729 0.883747 0.372768 0.716509 0.389557 0.743995 0.398275 0.758282 0.476840 0.886931 0.476480 0.887008 0.436105 0.897071 0.391903 0.890092 0.389442 0.889691</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_132aef04-2af1-4375-a056-4e63e951b9fd">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_b5dfc226-b6ec-441c-ad1f-73c80022deda">0.351672 0.883749 0.336117 0.881287 0.372768 0.716509 0.351672 0.883749</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_f71e763e-d8cb-4320-8ed8-5e070a053886">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_40be4cfd-1abb-467a-b4e3-20b22bd7ccf9">0.372768 0.716509 0.359885 0.560788 0.358238 0.540889 0.367656 0.542095 0.371278 0.542542 0.376197 0.543191 0.380641 0.543756 0.385626 0.544372 0.398388 0.546028 0.442593 0.551646 0.495094 0.578199 0.372768 0.716509</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_bf97c98c-d5d7-4795-a5e7-ce2b642741c0">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_76f26b27-98b4-45fd-9116-39bbbcfe7099">0.494283 0.550099 0.496843 0.550425 0.495196 0.578100 0.442593 0.551646 0.443092 0.543596 0.477470 0.547984 0.494283 0.550099</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_31b3acfa-ed83-41bf-a1f5-6b16a47cc72a">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_af8ad9e2-7929-4b60-82d0-6f9ec8e50101">0.442593 0.551646 0.495196 0.578100 0.495094 0.578199 0.442593 0.551646</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_b523892a-26bb-41f5-8e02-fc2384d6a2aa">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_6541111a-42dc-43d7-83d4-a1fa8a89fbf0">0.495094 0.578199 0.495196 0.578100 0.495187 0.578221 0.495094 0.578199</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_dd117970-b241-4568-8dba-66902f74b723">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_dd0e3bc3-f9a5-4682-85f4-0b2f496c3828">0.495094 0.578199 0.495187 0.578221 0.476840 0.886931 0.495094 0.578199</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_99e9dfd9-7ffc-4dcc-a752-5af1c85e962c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_98b0b1c7-2ed4-4831-8b0b-5c47e8092d08">0.389557 0.743995 0.372768 0.716509 0.495094 0.578199 0.476840 0.886931 0.398275 0.758282 0.389557 0.743995</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_706a16f9-8d62-419b-91a1-a57399db1f60">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_b6e60747-3d32-47cb-8215-21fd794e6bd7">0.002355 0.996536 0.002312 0.996512 0.006365 0.975418 0.002355 0.996536</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_d6f4fa17-c4ef-4542-b528-331f2fd2132f">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_28eecde4-5890-4fa7-bb8c-6cf95078f9d9">0.336452 0.494341 0.336446 0.494276 0.415976 0.532302 0.336452 0.494341</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_70193a3c-df91-4be5-a427-bbef41917994">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_ece29c4a-3704-4382-b38f-54da8ed1013a">0.336187 0.478632 0.337624 0.478802 0.418099 0.488899 0.415976 0.532302 0.336187 0.478632</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_316ef577-ea4d-4b28-bd04-73c4a798109d">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_e4619feb-1865-48f8-99cf-c61b1f215d16">0.418099 0.488899 0.485850 0.519410 0.487644 0.520222 0.488112 0.520412 0.495170 0.523599 0.487865 0.524403 0.415976 0.532302 0.418099 0.488899</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_261b9fb4-65e8-4dbb-87e2-89c4314d6fb7">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_92bc4a37-cd46-4593-b04f-84f22a7d5ebf">0.495170 0.523599 0.496990 0.524410 0.487812 0.525305 0.415976 0.532302 0.487865 0.524403 0.495170 0.523599</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_391cb445-7204-4e9e-8a7f-9f62f2596b1f">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_20ab0fcd-fe10-4102-9518-ba23c44cb0d4">0.926056 0.941331 0.925067 0.957257 0.917920 0.955196 0.918909 0.939273 0.926056 0.941331</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_0b95f5fb-b6ca-43de-9fb5-c49ea057ec01">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_82ae567e-111e-46a0-b0d7-9e3fca4c938f">0.918909 0.939273 0.917920 0.955196 0.910933 0.953314 0.911923 0.937389 0.918909 0.939273</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_80963c87-a76c-45da-81cc-c0d15ce4d3e6">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_5bedb31d-570c-4e92-bba8-d40a6a3c0e4b">0.911923 0.937389 0.910933 0.953314 0.904224 0.951680 0.905214 0.935748 0.911923 0.937389</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_ff85a1e0-35b5-4f32-a516-d21bc1f785bb">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_de2d4262-cf27-4c74-9983-d3a900ff7f2b">0.897514 0.933932 0.905214 0.935748 0.904224 0.951680 0.889910 0.948294 0.890887 0.932343 0.897514 0.933932</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_d6dc06ba-5ea8-4d0f-ae07-c83cf2c87c0c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_e1d5613a-b679-4996-9a28-ee689f4480a1">0.021801 0.949049 0.016774 0.941646 0.009910 0.938725 0.001592 0.939547 0.005217 0.908031 0.007403 0.889031 0.033170 0.953167 0.031502 0.967822 0.021801 0.949049</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_291dbaa2-24b4-419f-8542-93d8919f4d28">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_23438d0e-92f2-4930-8e45-820128330a9c">0.639775 0.379701 0.632089 0.378874 0.619154 0.377481 0.620924 0.361518 0.620981 0.347371 0.618963 0.335594 0.615925 0.322709 0.613317 0.311628 0.619229 0.312301 0.622602 0.323462 0.639775 0.379701</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_cf1721f8-8f09-43f5-bf50-a2313010c5ba">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_9b42aba5-a55e-4fcb-8129-ab1a63d57bc3">0.301674 0.418712 0.318897 0.411099 0.318337 0.427875 0.301115 0.435503 0.301674 0.418712</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_04662db3-ab71-4e02-a498-0aea4e8eb93a">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_41846d1e-1dbe-46d4-b3e3-6247cb929b0d">0.269147 0.410849 0.275534 0.415598 0.270965 0.422901 0.264578 0.418148 0.269147 0.410849</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_0938fdc1-f61b-42e0-bbf2-9b57f248baea">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_7d6bcbf2-5305-42aa-bf8e-dc20a0908ff8">0.258122 0.430530 0.264578 0.418148 0.270965 0.422901 0.264508 0.435290 0.260055 0.431997 0.258122 0.430530</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_81e36568-519d-4ef4-9df8-bad44dc28219">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_a785531d-5464-4ce0-bb44-90dc5ff2a966">0.324264 0.894559 0.326817 0.896003 0.332699 0.899253 0.328475 0.912088 0.320040 0.907385 0.324264 0.894559</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_e1b956c6-b8a3-470c-9fa3-42ed846570ae">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_83342be9-46d7-4993-9f20-33d1dfb4318d">0.320040 0.907385 0.328475 0.912088 0.327005 0.922378 0.318570 0.917668 0.320040 0.907385</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_b7b2387f-5f06-4de1-9f53-1fd028713139">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_d06e8b08-ebbd-4572-9995-62ee8f99fbe4">0.318570 0.917668 0.327005 0.922378 0.325367 0.936316 0.316932 0.931596 0.318570 0.917668</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_d2f8e2e3-0e8e-4473-8319-4969300bef81">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_97fb478f-53b8-4680-ab15-861d125bdc35">0.316932 0.931596 0.325367 0.936316 0.325430 0.941025 0.325427 0.941471 0.316992 0.936944 0.316932 0.931596</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_8144e1e7-4eb3-4679-894c-6ecefce370f4">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_1154d7ca-afde-49f5-af58-8797f32b1b2c">0.325427 0.941471 0.325435 0.942006 0.316992 0.936944 0.325427 0.941471</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_7d3a2b2f-4a81-4185-a10e-9b2142fa47a0">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_8145267a-2ae9-4acf-9b72-43141d6cc29d">0.316992 0.936944 0.325435 0.942006 0.325570 0.953495 0.317126 0.948761 0.316992 0.936944</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_244f67bc-43a1-48c7-8f80-8ab63564940a">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_84392a67-57a3-4eb6-8dba-888953a3c2f6">0.317126 0.948761 0.325570 0.953495 0.325859 0.968694 0.317427 0.963983 0.317126 0.948761</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_61517aa4-69b6-4972-8419-bbb004bf9e8e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_03c4684b-bbc8-4deb-88e9-d2533401c2aa">0.692628 0.993897 0.692560 0.993832 0.692921 0.994020 0.692628 0.993897</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_6e800ede-2e0b-4381-8b23-dc16006af2ab">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_89f029de-a1de-4ae1-919c-4e0927b16511">0.710445 0.548199 0.702514 0.546844 0.703375 0.524086 0.711307 0.525439 0.710707 0.541339 0.710445 0.548199</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_0413fe6a-6f4b-4e7c-9fbf-eeb34d066ca8">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_16ff10a8-7593-49f0-be7a-e7b6af4f086e">0.711307 0.525439 0.720255 0.526982 0.719382 0.549745 0.710445 0.548199 0.710707 0.541339 0.711307 0.525439</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_6d6906d8-875b-439c-8333-0142b3da1e92">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_60869f85-8139-4df7-8365-25c906376cd5">0.725220 0.550716 0.719382 0.549745 0.720255 0.526982 0.726083 0.527956 0.725482 0.543827 0.725220 0.550716</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_c9213763-11c1-4b02-a4bb-36eff7a00c45">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_02bd3db8-2b4d-4227-90e9-dd558748e1af">0.545181 0.256276 0.542200 0.262628 0.518163 0.313906 0.515610 0.319367 0.515414 0.319788 0.503475 0.322146 0.503466 0.321765 0.503250 0.316847 0.505069 0.302383 0.506770 0.291718 0.512130 0.278540 0.518782 0.267183 0.523490 0.260489 0.543320 0.256637 0.545181 0.256276</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_fde7db7c-262c-4b56-ba87-44b6bb484665">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_5847079b-4220-4655-a943-39002c82c8d5">0.515346 0.319918 0.503475 0.322146 0.515414 0.319788 0.515346 0.319918</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_ba80a1be-f6dd-49ad-a0ba-d62780976603">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_9549d2df-fbfd-472c-819d-2cca8b433cae">0.503479 0.322231 0.503475 0.322146 0.515346 0.319918 0.503479 0.322231</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_46092e1e-b733-4250-a8fc-ecdf0e133fc8">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_1d63f041-d8d9-44e6-9e89-56079b580062">0.503479 0.322231 0.515346 0.319918 0.515597 0.320401 0.503502 0.322789 0.503479 0.322231</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_6e766361-c4a5-4575-9790-0b6e8a67762e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_b158a112-d175-4dff-8b4f-7a0478319329">0.509412 0.361650 0.504837 0.350673 0.504010 0.334789 0.503502 0.322789 0.515597 0.320401 0.521423 0.331339 0.529126 0.345841 0.534841 0.356575 0.540442 0.367115 0.543634 0.373129 0.535424 0.374775 0.519641 0.377941 0.515344 0.372139 0.509412 0.361650</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_6eccb62e-7e39-4c09-8d3f-dc7c37912572">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_37cd604e-1f80-495d-96f3-b9509187e84e">0.696797 0.997500 0.696765 0.997509 0.696791 0.997490 0.696797 0.997500</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_59a480d3-8b98-4e8f-bb7c-8f911540051a">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_0950bc7f-9605-428a-af93-80dcd2ab81bc">0.626434 0.991280 0.608817 0.995477 0.606105 0.993955 0.599863 0.990469 0.611397 0.987729 0.617638 0.991210 0.623741 0.989757 0.626434 0.991280</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_1405d591-2906-4961-9d10-f2629b13fa6b">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_6ea38bb3-6799-4b1d-b406-0ecddcccf25c">0.056345 0.963984 0.048707 0.960052 0.043765 0.949837 0.039182 0.937117 0.036710 0.928202 0.041021 0.883680 0.043678 0.890645 0.048310 0.902778 0.059427 0.931922 0.064383 0.944917 0.067618 0.940465 0.075715 0.929287 0.081636 0.921120 0.088584 0.911539 0.094347 0.903585 0.097660 0.899011 0.093898 0.938568 0.090273 0.946377 0.084234 0.957156 0.077420 0.965253 0.072121 0.966856 0.064970 0.968087 0.062282 0.966804 0.056345 0.963984</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_b61c9fab-c3b4-4565-b7ea-5b4d01a75026">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_f149b02f-955f-42d7-b418-2026be4f5932">0.675850 0.548833 0.676819 0.524470 0.698843 0.525678 0.698526 0.533012 0.696910 0.532924 0.696232 0.549925 0.675850 0.548833</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_77db3d7a-b561-4914-b2fd-fbe986282479">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_ae2d04ed-aeeb-4708-ba98-2cfd709604fe">0.783376 0.547887 0.773264 0.545607 0.773683 0.546307 0.783814 0.548588 0.783376 0.547887</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_b75ccda8-26b0-4901-a7e8-dac18b998981">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_806f6ccc-932b-420f-88b1-ad660a5971f9">0.783814 0.548588 0.773683 0.546307 0.774002 0.546609 0.784119 0.548891 0.783814 0.548588</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_23efe063-4ace-4a88-915d-6000e0a9aa20">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_8a1e8b34-7bc1-4a49-99cb-281016099a64">0.784119 0.548891 0.774002 0.546609 0.774456 0.542840 0.784574 0.545122 0.784119 0.548891</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_09c58ccc-1cda-4964-af44-ce5aa527a7a5">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_5f0830b5-b3a3-4ba4-a8a7-9cafde5fcbdb">0.784574 0.545122 0.774456 0.542840 0.774926 0.536803 0.785062 0.539085 0.784574 0.545122</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_5c761857-a9bb-4eb0-b5fb-386f25203250">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_c24ca05d-7f2d-45cc-bafe-d44a6b6a7924">0.010093 0.995324 0.010738 0.975442 0.014204 0.975937 0.013559 0.995819 0.010093 0.995324</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_bfe7b652-7e86-4891-9d79-f620ea381762">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_ecc2ff4f-e9b1-4100-bfc4-7265062c0e6c">0.029544 0.996133 0.027147 0.996072 0.022210 0.995983 0.013559 0.995819 0.014204 0.975937 0.030186 0.976327 0.029745 0.990096 0.029544 0.996133</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_e878a8ee-f9fb-421a-8401-f9e4bcc57784">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_3f0cc039-29a8-4407-9215-ed695b33b541">0.994099 0.645189 0.994927 0.631897 0.998198 0.632632 0.997075 0.645843 0.996577 0.651636 0.993730 0.651017 0.994099 0.645189</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_66e7257b-241e-469d-9b03-3b4bcd3291b5">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_27e9111d-1693-424c-8d44-3c6fa26bd15c">0.317248 0.876660 0.317499 0.857828 0.320206 0.852236 0.328147 0.835833 0.330113 0.831777 0.331978 0.827942 0.331711 0.848529 0.329464 0.881632 0.327484 0.886593 0.324534 0.887032 0.321736 0.885599 0.319813 0.881885 0.317248 0.876660</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_b88a4072-8f24-4450-9383-59cbc99195dc">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_9a8d7a38-3db0-43e2-a719-a1c2b5ad282a">0.197924 0.393489 0.205775 0.392644 0.205755 0.393211 0.195703 0.394293 0.197924 0.393489</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_5697053b-5692-4d54-9234-66e1901b1c04">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_8cfb5cde-7431-4423-95c1-cb3c2ad698c5">0.205714 0.394405 0.204687 0.396569 0.202655 0.400834 0.199513 0.407390 0.196507 0.413666 0.194418 0.418060 0.191606 0.423931 0.183664 0.424799 0.181735 0.419443 0.180367 0.415422 0.180121 0.409492 0.180718 0.403204 0.183147 0.398891 0.191145 0.395974 0.195703 0.394293 0.205755 0.393211 0.205714 0.394405</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_e117a0a6-1f0a-4ca8-a304-6ef07b4fc720">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_1c27b6ca-7fdf-418b-84ea-f9ee0c549fe4">0.057545 0.979990 0.056914 0.996837 0.034030 0.992101 0.034660 0.975280 0.057545 0.979990</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_cd295bbb-e4d4-4887-ad71-5c0ba42c3fcb">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_d6819527-0f89-40b2-bb05-0721cea2a2f9">0.065036 0.976636 0.064312 0.994478 0.061052 0.993410 0.061784 0.975537 0.065036 0.976636</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_7c76af10-8061-47a8-bcac-b3e2610428fa">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_54fb2850-c4f8-473e-8cde-baa956eb15c7">0.068241 0.977784 0.067508 0.995660 0.064312 0.994478 0.065036 0.976636 0.065677 0.976859 0.068241 0.977784</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_6f3f971b-922d-4b04-8812-1c4db0dd27c0">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_057411df-82cc-4a51-9b52-370c0aaf5187">0.503579 0.960150 0.508183 0.962386 0.505736 0.967269 0.501132 0.965032 0.503579 0.960150</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_3e6c9a8f-cd16-49f5-bd3d-2f2d6fd1d4f9">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_adb1333e-fdac-4729-92ed-e630687e28e9">0.507789 0.958532 0.512393 0.960766 0.508183 0.962386 0.503579 0.960150 0.504437 0.959813 0.507789 0.958532</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_c0d08e08-464a-4984-a139-f1c2c683b2d2">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_355b1dab-14a4-4109-bbac-08bfc3b586dc">0.515585 0.943164 0.515690 0.942955 0.516367 0.941727 0.520256 0.943615 0.520956 0.943955 0.512393 0.960766 0.507789 0.958532 0.507870 0.958382 0.515585 0.943164</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_089baee9-37db-4f79-8a9a-0ce5161fdeb0">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_517f5e02-90e9-40a0-8bc0-f8e913ad609f">0.516264 0.941818 0.516367 0.941727 0.515690 0.942955 0.516264 0.941818</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_b64d3436-174d-4e96-96c8-c7b3ca68429f">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_78f8d10f-9066-46c8-82d5-cd8f1013683e">0.516324 0.941697 0.516367 0.941727 0.516264 0.941818 0.516324 0.941697</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_6fc3809d-76b5-41dc-a9c1-86799558466c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_9b77fe3b-dd72-41a8-9025-7cc4a0323cd7">0.020647 0.849497 0.023070 0.854941 0.023597 0.856109 0.025687 0.860809 0.027494 0.864857 0.016814 0.867714 0.015196 0.863611 0.014680 0.858488 0.014546 0.857214 0.013706 0.851345 0.001577 0.828244 0.010177 0.825975 0.020647 0.849497</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_186199d4-0efb-4a87-855a-d3e454c9fb52">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_60007e73-ac8c-4a4d-adfd-46a052fe469c">0.017469 0.867790 0.016814 0.867714 0.027494 0.864857 0.027591 0.865082 0.017469 0.867790</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_e3064f3f-1e3e-4131-9d40-83c50c4f947f">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_c5ba850d-3105-474a-94ce-f95102d184d0">0.017469 0.867790 0.027591 0.865082 0.027962 0.865926 0.020012 0.868053 0.017469 0.867790</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_54b578a3-f49a-4f77-8530-2ee5810bb027">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_96995e65-11a8-4ec4-959f-0721e4b624f2">0.020061 0.868178 0.020012 0.868053 0.027962 0.865926 0.028011 0.866051 0.020061 0.868178</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_d30d428c-8919-4a40-bf05-26bda5ad67d4">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_43f12488-3c20-4f3b-90d2-8ee0d2eb5760">0.020061 0.868178 0.028011 0.866051 0.033658 0.878669 0.033660 0.878862 0.033609 0.879932 0.025676 0.882064 0.025295 0.881110 0.025226 0.880934 0.020061 0.868178</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_6bbe8fe5-35f1-4d47-bf83-0756126e4dad">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_93a9cce2-030b-4770-ad88-406c87973f1a">0.033610 0.880046 0.025725 0.882164 0.025676 0.882064 0.033609 0.879932 0.033610 0.880046</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_4afb9b93-0322-4a7e-ad79-c464e489882c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_b9dfc993-169b-425c-b656-6c0ff55ed159">0.317080 0.813755 0.326042 0.809682 0.326104 0.809733 0.317131 0.813811 0.317080 0.813755</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_a27ec137-f70a-4557-a056-bc946dc866e6">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_a7ba3a29-c8fb-4059-8226-fe7481a69be3">0.317131 0.813811 0.326104 0.809733 0.331440 0.813489 0.332397 0.814168 0.322618 0.818617 0.321781 0.817883 0.317131 0.813811</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_5e339d19-92d3-4c8a-9f68-de61c60291af">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_4dad2d48-f857-440d-903d-3115fd217f01">0.556646 0.332198 0.556347 0.323841 0.549103 0.306599 0.549908 0.284713 0.557099 0.303280 0.557650 0.304720 0.562757 0.317905 0.565579 0.325192 0.577718 0.356567 0.576920 0.378747 0.564926 0.343182 0.561954 0.339947 0.558755 0.337128 0.556646 0.332198</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_057b84b7-afbe-4945-b012-eed5c2dd5c2e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_8460eecc-be9c-4bda-8754-59ac0bdd3fb3">0.032955 0.800397 0.032298 0.819268 0.002076 0.811317 0.002731 0.792430 0.032955 0.800397</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_5e18e4fe-bd26-48e6-9f6b-2c61cbb53159">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_3ef592e2-e1ce-41ad-9dd6-bd07d53dbe7b">0.002272 0.727908 0.001509 0.701210 0.027151 0.754402 0.032563 0.765557 0.033129 0.784665 0.003102 0.756937 0.002272 0.727908</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_01702b64-3f2e-4851-a410-75455dba2bea">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_73c41a72-a38c-4b02-9f4b-71449f865425">0.047824 0.861709 0.097553 0.867796 0.082861 0.871623 0.067243 0.875691 0.037261 0.864450 0.047824 0.861709</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_6b3e1b45-d70c-4ab4-8951-cf249fa6b83d">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_1b8cf433-0424-4640-b8aa-ed03f6330119">0.072581 0.974926 0.086833 0.977349 0.086011 0.996715 0.071759 0.994312 0.072581 0.974926</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_e02e079d-4265-4423-afc6-314cc1d0f6d8">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_e7886c0e-e8c5-44a7-ac8b-4a29f2effb12">0.630823 0.986875 0.642204 0.987094 0.641846 0.993904 0.641790 0.994864 0.631489 0.994671 0.630396 0.994646 0.630544 0.992001 0.630823 0.986875</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_f5ab114b-5f54-40b5-ab1c-400da16d4f0e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_289badc2-d4d9-46ab-9582-052541131ac1">0.332029 0.800793 0.317711 0.799807 0.317745 0.797485 0.318043 0.775609 0.321534 0.775853 0.331022 0.798401 0.332029 0.800793</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_c6d144e2-9f00-41c5-a4ff-dafc68b1be82">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_0fdc879a-f64c-438a-8e25-fe08d87632e0">0.756512 0.534825 0.768937 0.536718 0.768944 0.541121 0.768959 0.549655 0.756270 0.547733 0.756428 0.539218 0.756512 0.534825</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_46eeb30e-a3c8-4f9f-8556-64f52cee7a3e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_c10df063-4e51-462c-bf24-6310bbf77a2e">0.332344 0.745021 0.326944 0.755649 0.321404 0.766807 0.317486 0.766081 0.317787 0.742305 0.332344 0.745021</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_0529ef69-5a28-4bbc-bc3e-9e65f569cbeb">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_841c9d7a-654b-46b6-9958-5d1b07dccaa9">0.667558 0.995040 0.668170 0.986717 0.674071 0.988016 0.674907 0.988162 0.674365 0.995544 0.673524 0.995473 0.667558 0.995040</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_b089c422-04ea-482e-aab0-b73db388bf65">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_d3b6aa4d-bf0c-465d-915d-af468b31d925">0.478770 0.544659 0.477020 0.572442 0.469483 0.571686 0.471231 0.543924 0.478770 0.544659</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_ef7eb093-0c19-4f87-ba5b-04d20188f9cb">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_bfb634ac-9fbd-42dd-976c-5236007eee39">0.464730 0.543381 0.471231 0.543924 0.469483 0.571686 0.462998 0.571122 0.464233 0.551459 0.464730 0.543381</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_d0a8197d-ec15-4427-bde0-e84ff8682334">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_7052cbff-ab72-40b0-a465-e1071eb33d88">0.091293 0.992092 0.091864 0.987271 0.093281 0.975528 0.102670 0.979408 0.100661 0.995971 0.091293 0.992092</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_348b64bd-62fb-45e3-aa32-e30f5ca45c28">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_b1401fc5-c4f7-40a2-8aa7-2bb2141cc77b">0.318388 0.683122 0.332113 0.685336 0.332435 0.698338 0.318706 0.696125 0.318388 0.683122</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_02bbd041-cd69-4c5f-8ca2-bc672148748f">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_dd7ecbb0-67fc-4939-acf6-c604334abb74">0.318706 0.696125 0.332435 0.698338 0.331931 0.717328 0.318214 0.715136 0.318706 0.696125</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_e64f0a5c-e389-4a40-a9d7-7441d3faf8b3">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_fedf7a8f-9774-4ce7-8291-4c9f8438bfbe">0.318214 0.715136 0.331931 0.717328 0.331218 0.734192 0.317486 0.732002 0.318214 0.715136</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_e37fa782-7d2e-4d38-b954-2a4e2ba59950">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_0ef211f1-fd85-49f9-b1be-b907a03335c8">0.596711 0.529024 0.596714 0.547073 0.588541 0.548642 0.588548 0.530590 0.596711 0.529024</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_4371a132-f389-4154-83eb-4d78e8abbdb5">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_6cbb54a5-16cb-4ada-9f8c-1a262ff9183c">0.588548 0.530590 0.588541 0.548642 0.581421 0.549717 0.581258 0.531679 0.588548 0.530590</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_23261019-bb95-480e-beb1-677b8507703e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_c0471c00-a96d-4030-9847-72e4163e29b9">0.581421 0.549717 0.581284 0.549731 0.581258 0.531679 0.581421 0.549717</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_400366fe-2cda-4fe4-8089-f16dea77bbbc">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_9d480b5f-c575-4414-aef0-dcc74e7daa0a">0.581258 0.531679 0.581284 0.549731 0.579371 0.550014 0.579371 0.531962 0.581258 0.531679</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_9a6165ed-e791-4ba5-914c-a0553615a158">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_81bfc313-348d-4bf2-8ebc-8bf4eb2bac2f">0.579371 0.531962 0.579371 0.550014 0.572570 0.546160 0.572567 0.528106 0.579371 0.531962</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_0e69b5ac-e073-457f-ac77-b29f12857727">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_5048ecc6-3997-45ec-9955-429677f06a3b">0.572567 0.528106 0.572570 0.546160 0.567643 0.542548 0.567638 0.524512 0.572567 0.528106</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_9d531e9b-111c-4b7b-b8dd-10075aa2d45d">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_0a90bee3-9847-41da-a220-771ac5917a0f">0.567638 0.524512 0.567643 0.542548 0.562353 0.531417 0.562343 0.513359 0.567638 0.524512</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_a6e042cf-8509-4b48-a2c9-64c67d5f07c9">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_2060a26a-fb3a-4a6b-9a22-ee9847b4b751">0.116509 0.984746 0.116452 0.996325 0.107060 0.992174 0.107112 0.980594 0.107124 0.975833 0.116521 0.979986 0.116509 0.984746</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_39ebb480-c106-422c-a900-09a80083c177">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_d34afac9-ec5b-40a1-8325-484c70cd3003">0.475246 0.215526 0.491144 0.219443 0.499674 0.221544 0.489223 0.242651 0.483911 0.253369 0.464778 0.292032 0.455113 0.289741 0.456568 0.275591 0.458360 0.259423 0.462860 0.248242 0.468449 0.237572 0.473351 0.234295 0.475246 0.215526</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_af8f20b8-5a8e-4245-ab47-5691d515dab5">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_4a722437-baac-46db-a580-6334573a3f6d">0.464701 0.292197 0.455113 0.289741 0.464778 0.292032 0.464701 0.292197</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_5b6f17db-e89a-48cd-a6fb-2b366601c7d1">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_b7be5634-4a6f-49c3-b1d2-74dd36db75ef">0.455094 0.289890 0.455113 0.289741 0.464701 0.292197 0.455094 0.289890</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_60f6b73c-fe6e-4588-9cb2-dd1cfd058db8">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_1e520b63-f426-40cc-8b99-f0d6eaed8874">0.464759 0.292335 0.455074 0.290009 0.455094 0.289890 0.464701 0.292197 0.464759 0.292335</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_e0765e5f-b256-4a50-a9f1-fb67adcae6dc">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_141921f1-9f8f-4871-becc-29f69031cccc">0.455074 0.290009 0.464759 0.292335 0.470894 0.312240 0.474426 0.323729 0.491592 0.379393 0.484341 0.377698 0.468444 0.373982 0.468225 0.353691 0.463878 0.344094 0.459248 0.332627 0.455792 0.319297 0.455159 0.308484 0.454689 0.293815 0.455074 0.290009</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_dfbdef69-5f40-4f84-b422-d64eb0985b40">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_021bf29a-86c8-4d38-8105-783240afed54">0.317336 0.673710 0.317700 0.632012 0.327652 0.633691 0.327804 0.615699 0.331890 0.616400 0.331390 0.676065 0.327298 0.675389 0.317336 0.673710</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_16360a56-5376-4c51-a5fb-e6dfb044b1dd">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_af0b5cfd-17a5-4bdf-bf8a-77d8caafa024">0.211064 0.926005 0.216449 0.939725 0.218441 0.944816 0.227007 0.966654 0.197508 0.957752 0.196847 0.938277 0.191367 0.932123 0.185700 0.918302 0.181351 0.904651 0.180586 0.887780 0.180047 0.872713 0.179907 0.868814 0.181675 0.854731 0.183329 0.844530 0.188503 0.833544 0.194904 0.825087 0.200815 0.818261 0.202774 0.798496 0.229969 0.806944 0.205368 0.851313 0.193371 0.872939 0.191549 0.876234 0.205588 0.912028 0.211064 0.926005</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_01752ac8-9ed5-42b4-b4e4-70aef0a3f36c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_5ebf6321-b399-41f8-b324-c702d62a5272">0.032880 0.662265 0.032606 0.670952 0.021969 0.671064 0.021314 0.692218 0.002041 0.692443 0.002695 0.671267 0.002958 0.662567 0.032880 0.662265</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_74ce5f7b-fcb4-44d0-ae9e-a5a68df50fbd">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_06ed4c4b-b735-4fac-a024-79e6ca5fad01">0.121487 0.975312 0.140802 0.976606 0.140232 0.996205 0.120917 0.994887 0.121487 0.975312</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_769b25aa-2693-4ff8-8830-73fefc4fb60e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_d3670ae3-32f9-4ca1-a639-28a8e7ec71d2">0.151897 0.995744 0.152878 0.983869 0.156614 0.982495 0.155632 0.994387 0.151897 0.995744</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_b81e2be1-0bd3-4707-85f6-e849781e74df">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_04e356ae-2b87-40b7-aa5f-3f03b729e845">0.148596 0.995181 0.149576 0.983305 0.152878 0.983869 0.151897 0.995744 0.148596 0.995181</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_8bf25896-aa54-48d3-95bd-eed79a9dd8f3">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_870dece4-aff6-41cf-8dad-7d4b013a4ba5">0.145043 0.988574 0.146022 0.976681 0.149576 0.983305 0.148596 0.995181 0.145043 0.988574</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_e72640c8-4d4f-43ca-96f2-a29959e2c74f">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_49d68266-d192-4537-b64d-bca5e6d8f3b6">0.214231 0.414140 0.220416 0.417833 0.215734 0.424162 0.209539 0.420434 0.214231 0.414140</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_30840502-5751-473f-a586-331fe61a8e29">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_f9a86226-ceeb-465a-8d49-37c2d2b98771">0.220645 0.403427 0.221221 0.402459 0.223709 0.398253 0.228648 0.401199 0.229916 0.401965 0.223443 0.412893 0.220416 0.417833 0.214231 0.414140 0.217247 0.409172 0.220645 0.403427</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_ab0fc940-6170-4db4-b7ef-2bb0d3bb5ab2">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_3e052921-667f-4788-a9ca-39954247d1b9">0.012325 0.627399 0.012517 0.620544 0.013527 0.612739 0.001799 0.594915 0.011662 0.593451 0.027241 0.632707 0.029311 0.637928 0.031012 0.642197 0.032981 0.647156 0.032965 0.648045 0.032848 0.651943 0.026951 0.652812 0.024785 0.649289 0.024284 0.648479 0.021323 0.643667 0.018671 0.639539 0.014488 0.634634 0.012325 0.627399</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_3335ac61-b269-4c77-98a1-83182e9668bb">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_9e09bb97-39d7-4fc0-bc3d-4a3209e2d8df">0.317372 0.601400 0.324189 0.599712 0.330478 0.603146 0.332089 0.604032 0.323656 0.606082 0.322372 0.605116 0.317372 0.601400</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_09be6a04-4b92-4918-8535-552683450fbd">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_9965b758-1361-4f2b-ab4e-2fe590b31a0f">0.581472 0.312482 0.581802 0.295921 0.588434 0.310288 0.590981 0.315804 0.594440 0.323315 0.597563 0.330088 0.601065 0.337659 0.610023 0.357085 0.609616 0.378339 0.600846 0.348954 0.597172 0.350144 0.593925 0.349597 0.590434 0.343604 0.587979 0.333329 0.585964 0.326688 0.581472 0.312482</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_c02cf462-2782-4f6b-bcce-dfaabf3e9904">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_650c432a-3c25-4491-8835-b515d3fb5037">0.656830 0.995127 0.657017 0.987702 0.664191 0.986500 0.663940 0.996598 0.656830 0.995127</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_8e1f1b45-85f4-489a-b931-affd5a1f7f8d">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_62b26d31-6bd5-465e-97a2-df3e05f0504f">0.170158 0.984123 0.170727 0.983885 0.168432 0.994496 0.170158 0.984123</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_4bbe93f4-0660-46ab-a96d-c3762d182ca3">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_17e248b4-0ba2-420d-bde7-f208c6d1acf7">0.170158 0.984123 0.168432 0.994496 0.168128 0.994632 0.170158 0.984123</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_60c457a0-9343-4958-ad00-7a2268c9ab6e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_e389807e-6516-424e-9dc0-c28ee34c5b66">0.170158 0.984123 0.168128 0.994632 0.164882 0.994112 0.166913 0.983582 0.170158 0.984123</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_ad595293-e69e-4026-9cd9-0f09db7d49ef">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_b17f8ef7-573b-4807-a63d-42c28e035070">0.164882 0.994112 0.160831 0.987442 0.162843 0.976932 0.166913 0.983582 0.164882 0.994112</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_a2ea3bf4-8f77-4235-a3f6-3bf4a8467d9e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_7c18a585-5054-4e78-91b2-30c637df3116">0.284989 0.435926 0.279542 0.430916 0.284546 0.422593 0.289993 0.427633 0.284989 0.435926</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_2ced3cc2-4f9c-4ae3-bb80-874153c74650">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_7ba925ce-5c93-4049-b943-4b5eec7de9be">0.289993 0.427633 0.284546 0.422593 0.287783 0.416215 0.294035 0.412561 0.296924 0.413800 0.293231 0.421252 0.289993 0.427633</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_61808122-c639-45ae-ac0c-816ce710d744">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_39edfa87-c05f-434b-9209-5b32eff1eba7">0.287783 0.416215 0.290400 0.410919 0.290432 0.410889 0.287783 0.416215</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_95bc3b01-f347-461b-b3f2-bd68b03a000d">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_6d50feaa-374f-45ca-93f7-3b7ab167a244">0.287783 0.416215 0.290432 0.410889 0.294035 0.412561 0.287783 0.416215</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_1d28de57-73d3-476b-abfe-c56b6012ab4d">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_d4fdc428-85d8-45a0-a931-614480fd4c97">0.166210 0.974859 0.170025 0.982475 0.170727 0.983885 0.170158 0.984123 0.166913 0.983582 0.162843 0.976932 0.166210 0.974859</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_25dfffed-441f-403d-bc33-9ace5eaa1c1c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_5fbf0c72-1fda-4acb-953b-303989e5bc43">0.294344 0.420739 0.292150 0.426638 0.289993 0.427633 0.293231 0.421252 0.296924 0.413800 0.294344 0.420739</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_65d53b23-8fb7-4e14-bca0-e56e207f199c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_1bacfc75-4f45-4cef-956b-208bf88e6298">0.679740 0.992274 0.682184 0.988377 0.679654 0.994624 0.679740 0.992274</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_3f3f4eed-5d1c-4eb5-a42f-dc756192ceb4">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_7a752e55-018a-4ba2-9657-1fc9e38dc75f">0.317594 0.588650 0.321048 0.582736 0.324841 0.576279 0.327646 0.571468 0.331837 0.564308 0.329872 0.569206 0.327517 0.575302 0.324548 0.584976 0.320806 0.589921 0.317567 0.589432 0.317255 0.589212 0.317594 0.588650</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_52ad8d74-7013-47f2-81a4-17c5a4ac1c79">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_04b680d8-de5e-4eb6-8f9e-6648b1c5a510">0.789102 0.535832 0.795917 0.548814 0.791747 0.550318 0.788987 0.540161 0.789102 0.535832</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_ec6eb19a-39c7-49dd-84fe-889393d2b673">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_50e0d8b7-e239-487a-b5f3-8490d90d4b3d">0.686146 0.987607 0.688514 0.993040 0.688456 0.995742 0.686146 0.987607</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_60785d7c-c0ba-4c9c-9f57-3413c42e4d27">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_9de49b33-e2fd-48f7-b85b-ff431d6b3aef">0.180768 0.996130 0.174963 0.991903 0.175492 0.976044 0.181297 0.980266 0.180768 0.996130</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_dd512964-a362-4d60-9e75-2e7987f8b6a8">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_f5194ac0-4a6b-4ee5-8f54-0243104667dc">0.332369 0.556367 0.317631 0.555447 0.318137 0.540930 0.325088 0.541369 0.332369 0.556367</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_7b2eb688-82c5-4e1f-9e2a-e3cdaec276d5">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_5fe4f157-c5f1-4dd4-8cd3-7e7aaeff883a">0.199930 0.996022 0.185614 0.992647 0.186016 0.976178 0.200166 0.979526 0.199930 0.996022</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_02332d14-9ae8-4112-b497-8833cd4dffa7">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_42158d0f-643f-4336-b788-dce0a5e179ee">0.211137 0.986713 0.211543 0.996807 0.204496 0.995802 0.203653 0.974677 0.211137 0.986713</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_cb44bcc7-4be6-48f7-82cb-4b8a18dc6b9c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_9e1d6e3e-d489-47b6-8f0f-0e3601cc6bae">0.215943 0.975760 0.219088 0.977504 0.218179 0.995494 0.214956 0.993692 0.215943 0.975760</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_ba9a87da-fb4e-47b2-ad71-cafad6df7153">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_cf20b60f-b5f2-4197-9088-1976428bcbc0">0.262395 0.979595 0.261357 0.995996 0.223219 0.991653 0.224256 0.975279 0.262395 0.979595</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_b7fb92e0-c9ab-4b1f-be81-2ab97ac1eac2">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_d11a1528-437e-462c-bdfc-25378d457cab">0.599898 0.549068 0.634789 0.511817 0.634694 0.513186 0.632814 0.540179 0.599738 0.551320 0.599898 0.549068</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_b142d05a-d308-4de7-a50b-19c9a08ebef4">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_e32fe2e6-6010-44d9-b6ea-326a62622bcc">0.729612 0.544811 0.748180 0.536877 0.752762 0.541567 0.734193 0.549509 0.729612 0.544811</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_97befcb5-51fe-452e-8a9d-804aa09f33ef">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_1d3a7d54-a725-471b-88d3-cd960799bbb4">0.524276 0.496848 0.524128 0.494902 0.553380 0.539592 0.558817 0.547958 0.559033 0.550737 0.526415 0.525003 0.524276 0.496848</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_17affb20-ec0e-4fbb-aa69-036a96f9bb88">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_bce65345-1a53-4981-aba1-8e09b9b64711">0.637558 0.546443 0.638431 0.523942 0.672351 0.527931 0.671474 0.550423 0.637558 0.546443</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_45cb83a2-bfe7-4fa0-a8a6-a2ffd00cdcbd">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_ab4f6edf-32bf-4b17-af17-ef12e743f918">0.012749 0.524660 0.033025 0.584835 0.023451 0.582951 0.009591 0.580224 0.001460 0.512716 0.009218 0.514281 0.012749 0.524660</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_d4605537-c24c-4df0-bb76-a7af7e81eeca">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_1a1fa276-b040-4611-b7ba-393874160de1">0.267466 0.975808 0.283866 0.976364 0.283055 0.995166 0.266655 0.994627 0.267466 0.975808</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_8801e200-e385-443d-bb8b-28810e733e57">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_19ababe4-ffaf-4c87-8cec-310ed2839029">0.005647 0.420995 0.033156 0.487318 0.031897 0.504366 0.001657 0.474405 0.004064 0.442183 0.005647 0.420995</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_167afa55-94f3-4296-89bd-9987e724c438">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_60c9009b-467b-414e-91b6-133ac52fd1e0">0.253376 0.436552 0.233608 0.431429 0.234376 0.409763 0.254145 0.414897 0.253376 0.436552</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_8616e0ef-48b7-4e29-a582-88d508644746">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_370a6840-32e8-44ae-a63f-6ada83e312ee">0.302538 0.994988 0.287525 0.992529 0.304507 0.975257 0.313063 0.976667 0.302538 0.994988</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_efd8a6a8-c60b-46af-b779-9a61c68f56e1">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_46cb6a42-1801-46e0-8cc6-1965a29d997c">0.317216 0.979489 0.331777 0.976044 0.340424 0.993942 0.331989 0.995948 0.317216 0.979489</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_dbb9a38a-5ba3-44e8-88e9-02c28f80a8b8">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_b361a25c-4faf-4b35-899c-28636caef677">0.350851 0.995237 0.344220 0.994219 0.345213 0.987631 0.346861 0.976578 0.353496 0.977576 0.353430 0.978042 0.350851 0.995237</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_287e0ee0-29e3-4a4c-b7e5-b4b685878936">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_b0f1c18f-1bcb-45f5-9a0f-7b2e4beb13f1">0.331530 0.533010 0.317049 0.532304 0.317604 0.519270 0.331971 0.519981 0.331530 0.533010</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_4997aa25-f698-482d-979c-2359010b945f">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_4f97f8c2-fd1f-44dc-ba7c-f5957a972911">0.332188 0.489246 0.320733 0.509340 0.317523 0.508295 0.318383 0.484735 0.318405 0.484097 0.332485 0.488699 0.332188 0.489246</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_16be5ae5-4a53-457d-8696-e63315ec13c3">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_5c97b38b-1a3e-4a8f-b5ae-7a18258917b7">0.652748 0.988409 0.653341 0.995621 0.646515 0.993981 0.645951 0.987100 0.652748 0.988409</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_00784383-6b85-4401-800e-fdf4cc620e2d">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_5e00f454-2b27-4123-9ab5-1621c14bca25">0.325880 0.460380 0.332340 0.476092 0.317234 0.473941 0.317840 0.459229 0.318206 0.450453 0.321845 0.450976 0.325880 0.460380</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_f3699f9b-7607-4ecc-81a0-c94b157fd70c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_e7342884-191e-4a44-98f7-6b924bac32c0">0.248433 0.270419 0.248379 0.271658 0.247895 0.283120 0.247636 0.289453 0.243858 0.379327 0.036926 0.335630 0.067256 0.277975 0.080392 0.253011 0.083440 0.247208 0.088960 0.236709 0.089563 0.235576 0.097332 0.220793 0.249103 0.254256 0.248433 0.270419</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_6abc7193-0395-4fbe-8b05-3b5014becdcf">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_879610be-5590-40b8-bc0e-4fe5c282fbd9">0.230044 0.433049 0.182900 0.791121 0.179513 0.790288 0.226713 0.432257 0.230044 0.433049</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_e7c60039-b6bb-43a2-aaa2-99f0e5fe965e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_bcfbaa14-5403-4822-8c0c-ba3c3b51772d">0.123263 0.393731 0.128813 0.394618 0.148056 0.397635 0.157453 0.399129 0.172928 0.401556 0.175680 0.402000 0.158108 0.914848 0.155124 0.920070 0.149932 0.929148 0.143672 0.940080 0.138337 0.949399 0.131044 0.962156 0.128129 0.967237 0.122578 0.953103 0.110120 0.921397 0.104933 0.908201 0.101954 0.900623 0.120074 0.393240 0.123263 0.393731</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_0ce72caa-7cdc-40a6-b4cc-447c7f8ea43c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_4afc7d45-e14e-401c-af18-61bb810438aa">0.596138 0.995985 0.357732 0.982481 0.358026 0.975403 0.596409 0.989000 0.596138 0.995985</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_0be46f15-9c03-4613-a2f4-5eff3052d034">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_61e35ab2-9ee2-45ca-912e-53ca9dc47722">0.282493 0.285981 0.275168 0.261972 0.273961 0.257998 0.252261 0.186744 0.451031 0.233144 0.446992 0.323839 0.446702 0.330409 0.446373 0.337625 0.446141 0.342961 0.445523 0.356861 0.293748 0.322955 0.291758 0.316454 0.289095 0.307697 0.287303 0.301836 0.284903 0.293910 0.282701 0.286689 0.282493 0.285981</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_56045b2e-a4c2-4ae3-afda-eb12e01f6b81">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_76b56a11-8f91-4f50-bdc6-06fa97fec6fd">0.445523 0.356948 0.293776 0.323050 0.293748 0.322955 0.445523 0.356861 0.445523 0.356948</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_15bd6f0d-eb97-4dc8-9bbe-290fb9f94ad5">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_d7af22b7-65f7-48a1-b743-d55ab44e44b6">0.444498 0.379937 0.301451 0.348253 0.293776 0.323050 0.445523 0.356948 0.444498 0.379937</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_81fc71e7-420d-4295-b809-9f81467d94af">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_ee0c2955-cda7-42cc-a80e-0a5901870e34">0.849685 0.635446 0.840145 0.943821 0.840024 0.947679 0.839998 0.948684 0.839406 0.967787 0.677770 0.914037 0.677603 0.909984 0.676923 0.894251 0.676873 0.893210 0.676707 0.889215 0.670195 0.738269 0.688901 0.578498 0.689231 0.575641 0.849772 0.632534 0.849685 0.635446</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_f9f19a41-61e5-4ec6-b208-23325b336a38">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_3f135729-afd6-4f71-aa58-0c82431a18ee">0.248333 0.100781 0.248140 0.106224 0.247865 0.113617 0.247623 0.120288 0.247357 0.127764 0.244268 0.212728 0.036889 0.135756 0.065896 0.078980 0.074301 0.062531 0.077575 0.056102 0.080505 0.050370 0.083756 0.044019 0.086141 0.039345 0.092357 0.027170 0.248850 0.086597 0.248333 0.100781</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_a5d9a8b0-c370-4993-a752-80f3b83d8f4e">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_fea05f93-26c0-48da-b29c-85fb7fc5e8e8">0.033163 0.003912 0.005782 0.413553 0.001983 0.412758 0.029421 0.003139 0.033163 0.003912</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_224c7706-467d-41c0-a423-5015e30d630c">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_5fbd2ae0-c360-4aee-86ab-bf58ae52f786">0.292079 0.453222 0.297565 0.454235 0.302954 0.455211 0.313541 0.457144 0.306111 0.899986 0.297105 0.916286 0.295006 0.920075 0.289347 0.930322 0.283584 0.940741 0.268821 0.967456 0.267138 0.963848 0.256087 0.940099 0.233423 0.891399 0.241897 0.444066 0.292079 0.453222</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_cd161a62-2dac-4398-98de-4c4012579c32">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_f2d6dd69-b26f-4467-852d-57ccdf116f88">0.504714 0.495617 0.520700 0.932908 0.516833 0.932159 0.500900 0.494893 0.504714 0.495617</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_4347f217-9218-4441-bdbd-40914496ff79">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_40c22238-7bbd-4b6a-83c1-eb6fd5173018">0.086321 0.394167 0.093968 0.395491 0.095862 0.395814 0.097659 0.396153 0.092503 0.749000 0.090633 0.752489 0.088661 0.756184 0.080696 0.771121 0.077981 0.776215 0.068626 0.793747 0.036919 0.853211 0.044412 0.386904 0.086321 0.394167</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_7c373fd3-eeb9-468f-84e8-4eb1f713cbc6">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_d1ab7979-727f-4ae0-8531-6c7c85f8c705">0.666103 0.651501 0.649355 0.952310 0.524687 0.880473 0.527403 0.721856 0.541625 0.581978 0.542227 0.576075 0.542819 0.570314 0.544156 0.557176 0.667176 0.632344 0.666103 0.651501</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_dbae8f1c-1ac6-4617-bdd0-239588c8b0ac">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_eb09e293-e715-4edd-accc-33b5c5e6f967">0.649343 0.952460 0.524683 0.880630 0.524687 0.880473 0.649355 0.952310 0.649343 0.952460</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
							<app:target uri="#UUID_3bd1062e-f5de-4692-8a17-4d6cdaba5a91">
								<app:TexCoordList>
									<app:textureCoordinates ring="#UUID_a4d5a952-27f6-4331-b474-316f4e7e02a9">0.648466 0.968241 0.524407 0.896968 0.524451 0.894477 0.524683 0.880630 0.649343 0.952460 0.648466 0.968241</app:textureCoordinates>
								</app:TexCoordList>
							</app:target>
						</app:ParameterizedTexture>
					</app:surfaceDataMember>
				</app:Appearance>
			</app:appearance>
			<gen:stringAttribute name="citygrid_UnitID">
				<gen:value>DEHHALKAJ0000ytX</gen:value>
			</gen:stringAttribute>
			<gen:doubleAttribute name="Grundfläche 2D">
				<gen:value>155.304588</gen:value>
			</gen:doubleAttribute>
			<gen:doubleAttribute name="Grundhöhe NN">
				<gen:value>20.351</gen:value>
			</gen:doubleAttribute>
			<bldg:lod2Solid><gml:Solid><gml:exterior><gml:CompositeSurface><gml:surfaceMember xlink:href="#UUID_97955ece-d243-510c-afcd-5f7814d4fddc"/><gml:surfaceMember xlink:href="#UUID_ba6e0e6c-57ec-5c36-8db6-ce0967a8b72a"/><gml:surfaceMember xlink:href="#UUID_3ee0c131-a1f3-594a-8ba5-07432165537b"/><gml:surfaceMember xlink:href="#UUID_230b8066-b8e9-590d-a194-82e761a25582"/><gml:surfaceMember xlink:href="#UUID_d375e78b-2424-5c5f-b59b-f484ce52a44b"/><gml:surfaceMember xlink:href="#UUID_f44f71a5-557e-5f46-973b-a67f0783ff1c"/><gml:surfaceMember xlink:href="#UUID_569424ab-4916-597a-b15d-c2fec820f416"/><gml:surfaceMember xlink:href="#UUID_ca621ad4-e255-5c7c-8939-a373a92a4af0"/><gml:surfaceMember xlink:href="#UUID_f9ae6124-533e-5495-b157-b32683e0819d"/><gml:surfaceMember xlink:href="#UUID_a69e8088-5309-5ed6-be3b-6c8647237366"/><gml:surfaceMember xlink:href="#UUID_39d95fe7-cc70-5f19-900d-98fa6b7f1658"/><gml:surfaceMember xlink:href="#UUID_433a1365-39e7-5809-9735-4b52693e900f"/><gml:surfaceMember xlink:href="#UUID_d352bfb9-e062-5e5f-9f3a-f732c2b4a11e"/><gml:surfaceMember xlink:href="#UUID_290a5d66-599f-5558-a8d2-b1cc77d9d96a"/><gml:surfaceMember xlink:href="#UUID_eb4a9143-eaa6-52c9-a35e-12fb82f62658"/><gml:surfaceMember xlink:href="#UUID_48365b13-dd3e-5a17-9741-09b1975c8ef1"/><gml:surfaceMember xlink:href="#UUID_28f579cf-8dee-56f9-be1b-6e25948bd59e"/><gml:surfaceMember xlink:href="#UUID_3db674cb-ce9e-5cd8-9359-f554c3c3497a"/><gml:surfaceMember xlink:href="#UUID_a7d15416-9582-58af-a166-b2380a58a9d0"/><gml:surfaceMember xlink:href="#UUID_2f8d5523-3d42-5617-adbd-734bb7a8b5ab"/><gml:surfaceMember xlink:href="#UUID_1cf425fa-2cb7-5a3f-9c04-16cbcca84595"/></gml:CompositeSurface></gml:exterior></gml:Solid></bldg:lod2Solid><bldg:boundedBy><bldg:RoofSurface gml:id="UUID_71eafe0a-8483-5a7d-9b40-a0cdeff07cde"><bldg:lod2MultiSurface><gml:MultiSurface><gml:surfaceMember><gml:Polygon gml:id="UUID_97955ece-d243-510c-afcd-5f7814d4fddc"><gml:exterior><gml:LinearRing gml:id="UUID_518da961-050c-5829-961e-63525803b63e"><gml:posList srsDimension="3">564772.941 5934062.712 36.799 564778.076 5934062.937 35.737 564778.610 5934062.961 35.626 564778.531 5934062.950 35.643 564778.087 5934062.889 35.736 564778.082 5934062.888 35.737 564773.005 5934062.197 36.797 564772.941 5934062.712 36.799</gml:posList></gml:LinearRing></gml:exterior></gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_ba6e0e6c-57ec-5c36-8db6-ce0967a8b72a"><gml:exterior><gml:LinearRing gml:id="UUID_b67f32aa-8787-56d0-85b0-88f5e301066d"><gml:posList srsDimension="3">564776.756 5934076.258 35.715 564776.855 5934076.271 35.695 564771.405 5934074.130 36.863 564771.250 5934075.507 36.865 564776.756 5934076.258 35.715</gml:posList></gml:LinearRing></gml:exterior></gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_3ee0c131-a1f3-594a-8ba5-07432165537b"><gml:exterior><gml:LinearRing gml:id="UUID_ee1c5178-3188-557f-8d44-ef51873cb577"><gml:posList srsDimension="3">564778.094 5934062.908 35.831 564772.876 5934062.764 36.473 564767.982 5934061.546 35.743 564767.349 5934061.388 35.647 564767.330 5934061.517 35.810 564767.312 5934061.654 35.981 564767.237 5934062.208 36.674 564767.212 5934062.396 36.910 564767.125 5934063.045 37.722 564766.828 5934065.239 40.468 564766.563 5934065.204 40.467 564766.478 5934065.840 41.263 564766.458 5934065.988 41.448 564766.404 5934066.386 41.948 564766.349 5934066.793 42.456 564766.209 5934067.831 43.757 564767.116 5934067.948 43.757 564767.120 5934067.949 43.758 564777.239 5934069.240 43.758 564777.244 5934069.241 43.758 564778.003 5934069.337 43.757 564778.008 5934069.338 43.758 564778.065 5934068.912 43.225 564778.193 5934067.957 42.029 564778.248 5934067.560 41.532 564778.278 5934067.331 41.245 564778.047 5934067.300 41.243 564778.343 5934065.106 38.497 564778.472 5934064.153 37.304 564778.501 5934063.932 37.027 564778.556 5934063.531 36.525 564778.562 5934063.488 36.471 564778.637 5934062.923 35.763 564778.094 5934062.908 35.831</gml:posList></gml:LinearRing></gml:exterior></gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_230b8066-b8e9-590d-a194-82e761a25582"><gml:exterior><gml:LinearRing gml:id="UUID_4df74e9e-21c9-56fb-9c4f-6720230efa7c"><gml:posList srsDimension="3">564778.007 5934069.345 43.777 564777.981 5934069.533 43.551 564777.917 5934070.005 42.986 564777.871 5934070.350 42.573 564777.817 5934070.755 42.088 564777.771 5934071.092 41.685 564777.744 5934071.286 41.453 564777.514 5934071.254 41.455 564777.222 5934073.425 38.855 564777.205 5934073.547 38.710 564777.106 5934074.281 37.831 564777.103 5934074.302 37.805 564777.073 5934074.523 37.541 564777.039 5934074.765 37.251 564777.016 5934074.945 37.035 564776.980 5934075.213 36.714 564776.953 5934075.413 36.475 564776.953 5934075.416 36.472 564776.848 5934076.189 35.546 564771.404 5934074.242 37.018 564766.223 5934074.604 35.812 564765.559 5934074.649 35.658 564765.623 5934074.182 36.218 564765.647 5934074.003 36.433 564765.679 5934073.759 36.724 564765.709 5934073.539 36.988 564765.742 5934073.292 37.283 564765.828 5934072.662 38.038 564766.120 5934070.490 40.639 564765.855 5934070.455 40.640 564766.081 5934068.778 42.649 564766.192 5934067.961 43.627 564766.208 5934067.837 43.775 564767.116 5934067.953 43.776 564767.120 5934067.953 43.776 564777.239 5934069.247 43.777 564777.244 5934069.248 43.776 564778.002 5934069.344 43.777 564778.007 5934069.345 43.777</gml:posList></gml:LinearRing></gml:exterior></gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_d375e78b-2424-5c5f-b59b-f484ce52a44b"><gml:exterior><gml:LinearRing gml:id="UUID_ccaf67eb-8306-5516-a441-ca9dcebd0cdf"><gml:posList srsDimension="3">564766.380 5934074.843 35.776 564771.298 5934075.513 36.746 564771.453 5934074.136 36.743 564766.237 5934074.665 35.744 564765.570 5934074.733 35.616 564765.702 5934074.751 35.643 564766.216 5934074.821 35.744 564766.250 5934074.824 35.750 564766.380 5934074.843 35.776</gml:posList></gml:LinearRing></gml:exterior></gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_f44f71a5-557e-5f46-973b-a67f0783ff1c"><gml:exterior><gml:LinearRing gml:id="UUID_f0c3cdee-5e70-54b2-83f3-3d6bc6cebe00"><gml:posList srsDimension="3">564767.339 5934061.427 35.643 564767.783 5934061.488 35.730 564767.977 5934061.515 35.769 564768.177 5934061.541 35.808 564772.905 5934062.184 36.740 564772.841 5934062.700 36.740 564767.969 5934061.574 35.769 564767.339 5934061.427 35.643</gml:posList></gml:LinearRing></gml:exterior></gml:Polygon></gml:surfaceMember></gml:MultiSurface></bldg:lod2MultiSurface></bldg:RoofSurface></bldg:boundedBy><bldg:boundedBy><bldg:WallSurface gml:id="UUID_d237e33e-a462-53d3-b7f5-7b2134a3447b"><bldg:lod2MultiSurface><gml:MultiSurface><gml:surfaceMember><gml:Polygon gml:id="UUID_569424ab-4916-597a-b15d-c2fec820f416">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_a84cec33-8966-59d6-bb16-f7912ee05982">
											<gml:posList srsDimension="3">
														564778.557 5934063.524 20.351 564778.551 5934063.567 20.351
														564778.497 5934063.965 20.351 564778.468 5934064.185 20.351
														564778.046 5934067.307 20.351 564778.046 5934067.307 41.237
														564778.340 5934065.130 38.477 564778.468 5934064.185 37.279
														564778.497 5934063.965 37.000 564778.551 5934063.567 36.496
														564778.557 5934063.524 36.441 564778.632 5934062.963 35.730
														564778.632 5934062.963 20.351 564778.557 5934063.524 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_ca621ad4-e255-5c7c-8939-a373a92a4af0">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_9bf460a0-4a86-5457-bbcf-ae8407147724">
											<gml:posList srsDimension="3">
														564778.247 5934067.565 20.351 564778.193 5934067.960 20.351
														564778.009 5934069.330 20.351 564777.918 5934069.999 20.351
														564777.770 5934071.101 20.351 564777.743 5934071.297 20.351
														564777.743 5934071.297 41.463 564777.770 5934071.101 41.693
														564777.816 5934070.760 42.092 564777.871 5934070.349 42.572
														564777.918 5934069.999 42.981 564777.983 5934069.521 43.541
														564778.009 5934069.330 43.764 564778.066 5934068.908 43.229
														564778.193 5934067.960 42.027 564778.247 5934067.565 41.527
														564778.277 5934067.338 41.239 564778.277 5934067.338 20.351
														564778.247 5934067.565 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_f9ae6124-533e-5495-b157-b32683e0819d">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_ce898ced-6504-5bf5-8866-544bb5055ef0">
											<gml:posList srsDimension="3">
														564777.099 5934074.334 37.876 564777.199 5934073.590 38.747
														564777.216 5934073.467 38.891 564777.513 5934071.266 41.465
														564777.513 5934071.266 20.351 564777.096 5934074.356 20.351
														564777.066 5934074.580 20.351 564777.032 5934074.826 20.351
														564777.008 5934075.008 20.351 564776.944 5934075.482 20.351
														564776.944 5934075.482 36.534 564776.971 5934075.280 36.771
														564777.008 5934075.008 37.089 564777.032 5934074.826 37.302
														564777.066 5934074.580 37.589 564777.096 5934074.356 37.851
														564777.099 5934074.334 37.876
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_a69e8088-5309-5ed6-be3b-6c8647237366">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_c3b45f53-98c4-5055-bb66-fdcbd59f4209">
											<gml:posList srsDimension="3">
														564776.944 5934075.485 20.351 564776.944 5934075.485 36.531
														564776.944 5934075.482 36.534 564776.944 5934075.482 20.351
														564776.944 5934075.485 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_39d95fe7-cc70-5f19-900d-98fa6b7f1658">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_7feca1b3-7f6e-5891-8c0a-417239b8215c">
											<gml:posList srsDimension="3">
														564776.838 5934076.269 20.351 564776.838 5934076.269 35.614
														564776.944 5934075.485 36.531 564776.944 5934075.485 20.351
														564776.838 5934076.269 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_433a1365-39e7-5809-9735-4b52693e900f">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_47464a0a-0c1a-5b85-ab01-77d8f55c8444">
											<gml:posList srsDimension="3">
														564778.277 5934067.338 20.351 564778.277 5934067.338 41.239
														564778.046 5934067.307 41.237 564778.046 5934067.307 20.351
														564778.277 5934067.338 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_d352bfb9-e062-5e5f-9f3a-f732c2b4a11e">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_7b1750c1-80da-57bb-b817-03e606d4f2e5">
											<gml:posList srsDimension="3">
														564777.513 5934071.266 20.351 564777.513 5934071.266 41.465
														564777.743 5934071.297 41.463 564777.743 5934071.297 20.351
														564777.513 5934071.266 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_290a5d66-599f-5558-a8d2-b1cc77d9d96a">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_aa4e4a86-70bf-5ed8-a4f2-db28a6ca3445">
											<gml:posList srsDimension="3">
														564776.740 5934076.256 20.351 564766.357 5934074.840 20.351
														564766.227 5934074.822 20.351 564766.193 5934074.818 20.351
														564765.549 5934074.730 20.351 564765.549 5934074.730 35.726
														564765.681 5934074.748 35.753 564766.193 5934074.818 35.861
														564766.227 5934074.822 35.868 564766.357 5934074.840 35.895
														564771.263 5934075.509 36.927 564776.740 5934076.256 35.637
														564776.838 5934076.269 35.614 564776.838 5934076.269 20.351
														564776.740 5934076.256 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_eb4a9143-eaa6-52c9-a35e-12fb82f62658">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_104984bb-f7dd-5fa1-b683-c2830ecb3e1f">
											<gml:posList srsDimension="3">
														564765.613 5934074.256 20.351 564765.637 5934074.074 20.351
														564765.671 5934073.827 20.351 564765.701 5934073.604 20.351
														564765.734 5934073.354 20.351 564766.117 5934070.513 20.351
														564766.117 5934070.513 40.658 564765.821 5934072.715 38.082
														564765.734 5934073.354 37.335 564765.701 5934073.604 37.043
														564765.671 5934073.827 36.782 564765.637 5934074.074 36.493
														564765.613 5934074.256 36.280 564765.549 5934074.730 35.726
														564765.549 5934074.730 20.351 564765.613 5934074.256 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_48365b13-dd3e-5a17-9741-09b1975c8ef1">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_4697548c-b767-5ba9-a2c7-acf4dcec38d9">
											<gml:posList srsDimension="3">
														564766.349 5934066.792 20.351 564766.404 5934066.389 20.351
														564766.457 5934065.993 20.351 564766.562 5934065.215 20.351
														564766.562 5934065.215 40.458 564766.477 5934065.846 41.258
														564766.457 5934065.993 41.444 564766.404 5934066.389 41.946
														564766.349 5934066.792 42.457 564766.210 5934067.823 43.764
														564766.193 5934067.949 43.617 564766.082 5934068.777 42.648
														564765.852 5934070.478 40.659 564765.852 5934070.478 20.351
														564766.349 5934066.792 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_28f579cf-8dee-56f9-be1b-6e25948bd59e">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_e698d5ce-7907-553a-b905-ae1549dd3ca1">
											<gml:posList srsDimension="3">
														564767.233 5934062.242 20.351 564767.307 5934061.693 20.351
														564767.325 5934061.557 20.351 564767.344 5934061.428 20.351
														564767.344 5934061.428 35.614 564767.325 5934061.557 35.778
														564767.307 5934061.693 35.950 564767.233 5934062.242 36.646
														564767.208 5934062.429 36.883 564767.121 5934063.073 37.699
														564766.827 5934065.250 40.459 564766.827 5934065.250 20.351
														564767.233 5934062.242 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_3db674cb-ce9e-5cd8-9359-f554c3c3497a">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_3cd3b00d-0f5c-51e9-a8a0-534efc3013ac">
											<gml:posList srsDimension="3">
														564765.852 5934070.478 20.351 564765.852 5934070.478 40.659
														564766.117 5934070.513 40.658 564766.117 5934070.513 20.351
														564765.852 5934070.478 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_a7d15416-9582-58af-a166-b2380a58a9d0">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_0fa938bb-2364-5599-9f47-f7141f75f656">
											<gml:posList srsDimension="3">
														564766.827 5934065.250 20.351 564766.827 5934065.250 40.459
														564766.562 5934065.215 40.458 564766.562 5934065.215 20.351
														564766.827 5934065.250 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember><gml:surfaceMember><gml:Polygon gml:id="UUID_2f8d5523-3d42-5617-adbd-734bb7a8b5ab"><gml:exterior><gml:LinearRing gml:id="UUID_da71bc13-fcb5-59d0-b807-cf568519959a"><gml:posList srsDimension="3">564778.096 5934062.890 20.351 564767.987 5934061.516 20.351 564767.344 5934061.428 20.351 564767.344 5934061.428 35.614 564767.791 5934061.489 35.686 564767.987 5934061.515 35.718 564768.188 5934061.543 35.751 564772.948 5934062.190 36.521 564778.096 5934062.890 35.805 564778.101 5934062.891 35.804 564778.551 5934062.952 35.741 564778.632 5934062.963 35.730 564778.632 5934062.963 20.351 564778.101 5934062.891 20.351 564778.096 5934062.890 20.351</gml:posList></gml:LinearRing></gml:exterior></gml:Polygon></gml:surfaceMember></gml:MultiSurface></bldg:lod2MultiSurface></bldg:WallSurface></bldg:boundedBy><bldg:boundedBy><bldg:GroundSurface gml:id="UUID_f3b44d70-c5a7-5b7e-b33c-82f1d3c310a0"><bldg:lod2MultiSurface><gml:MultiSurface><gml:surfaceMember><gml:Polygon gml:id="UUID_1cf425fa-2cb7-5a3f-9c04-16cbcca84595">
									<gml:exterior>
										<gml:LinearRing gml:id="UUID_91256644-78be-5952-a9a8-9b8e0c5b1022">
											<gml:posList srsDimension="3">
														564766.457 5934065.993 20.351 564766.404 5934066.389 20.351
														564766.349 5934066.792 20.351 564765.852 5934070.478 20.351
														564766.117 5934070.513 20.351 564765.734 5934073.354 20.351
														564765.701 5934073.604 20.351 564765.671 5934073.827 20.351
														564765.637 5934074.074 20.351 564765.613 5934074.256 20.351
														564765.549 5934074.730 20.351 564766.193 5934074.818 20.351
														564766.227 5934074.822 20.351 564766.357 5934074.840 20.351
														564776.740 5934076.256 20.351 564776.838 5934076.269 20.351
														564776.944 5934075.485 20.351 564776.944 5934075.482 20.351
														564777.008 5934075.008 20.351 564777.032 5934074.826 20.351
														564777.066 5934074.580 20.351 564777.096 5934074.356 20.351
														564777.513 5934071.266 20.351 564777.743 5934071.297 20.351
														564777.770 5934071.101 20.351 564777.918 5934069.999 20.351
														564778.009 5934069.330 20.351 564778.193 5934067.960 20.351
														564778.247 5934067.565 20.351 564778.277 5934067.338 20.351
														564778.046 5934067.307 20.351 564778.468 5934064.185 20.351
														564778.497 5934063.965 20.351 564778.551 5934063.567 20.351
														564778.557 5934063.524 20.351 564778.632 5934062.963 20.351
														564778.101 5934062.891 20.351 564778.096 5934062.890 20.351
														564767.987 5934061.516 20.351 564767.344 5934061.428 20.351
														564767.325 5934061.557 20.351 564767.307 5934061.693 20.351
														564767.233 5934062.242 20.351 564766.827 5934065.250 20.351
														564766.562 5934065.215 20.351 564766.457 5934065.993 20.351
													</gml:posList>
										</gml:LinearRing>
									</gml:exterior>
								</gml:Polygon></gml:surfaceMember></gml:MultiSurface></bldg:lod2MultiSurface></bldg:GroundSurface></bldg:boundedBy></bldg:Building>
	</cityObjectMember>
</CityModel>